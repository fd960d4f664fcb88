#include "pcvpc/bench/stall_probe.hpp"

#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <fstream>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <stdexcept>

namespace pcvpc::bench {

namespace {

std::int64_t nowNs(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

timespec toTimespec(std::int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1000000000);
  ts.tv_nsec = static_cast<long>(ns % 1000000000);
  return ts;
}

}  // namespace

void LatenessHistogram::add(double ms) {
  ms = std::max(0.0, ms);
  const auto bin = static_cast<std::size_t>(std::min<double>(kBins, ms / kBinMs));
  ++bins_[bin];
  ++count_;
  max_ms_ = std::max(max_ms_, ms);
}

double LatenessHistogram::percentile(double p) const {
  if (count_ == 0) return std::nan("");
  const auto rank = static_cast<std::int64_t>(std::clamp(
      std::ceil(p / 100.0 * static_cast<double>(count_)), 1.0, static_cast<double>(count_)));
  std::int64_t seen = 0;
  for (int b = 0; b < kBins; ++b) {
    seen += bins_[static_cast<std::size_t>(b)];
    if (seen >= rank) return std::min(max_ms_, (b + 1) * kBinMs);
  }
  return max_ms_;  // in the overflow bin
}

StallProbe::StallProbe(StallProbeOptions options) : o_(options) {
  if (!(o_.period_ms > 0.0) || !(o_.threshold_ms > 0.0) || o_.rt_priority < 0 ||
      o_.rt_priority > 99) {
    throw std::invalid_argument("StallProbe: period and threshold must be > 0, rt_priority 0..99");
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) == 0) {
    for (int c = 0; c < CPU_SETSIZE; ++c) {
      if (CPU_ISSET(c, &set)) cpus_.push_back(c);
    }
  }
  if (cpus_.empty()) cpus_.push_back(0);
  hist_.resize(cpus_.size());
}

StallProbe::~StallProbe() { stop(); }

void StallProbe::start() {
  if (!threads_.empty()) return;
  stop_ = false;
  ready_threads_ = 0;
  realtime_threads_ = 0;
  for (std::size_t i = 0; i < cpus_.size(); ++i) threads_.emplace_back([this, i] { run(i); });
  // Report the scheduling class once every thread has tried to set it.
  while (ready_threads_.load() < static_cast<int>(cpus_.size())) std::this_thread::yield();
  realtime_all_ = realtime_threads_.load() == static_cast<int>(cpus_.size());
}

void StallProbe::stop() {
  stop_ = true;
  for (auto& t : threads_) t.join();
  threads_.clear();
}

std::vector<Stall> StallProbe::stalls() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stalls_;
}

void StallProbe::run(std::size_t i) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpus_[i], &set);
  pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
  bool rt = false;
  if (o_.rt_priority > 0) {
    sched_param sp{};
    sp.sched_priority = o_.rt_priority;
    rt = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
  }
  if (rt) ++realtime_threads_;
  ++ready_threads_;

  const auto period_ns = static_cast<std::int64_t>(o_.period_ms * 1e6);
  const double threshold_ms = o_.threshold_ms;
  LatenessHistogram& hist = hist_[i];
  std::int64_t next = nowNs(CLOCK_MONOTONIC);
  while (!stop_.load(std::memory_order_relaxed)) {
    next += period_ns;
    const timespec ts = toTimespec(next);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    const std::int64_t now = nowNs(CLOCK_MONOTONIC);
    const double late_ms = 1e-6 * static_cast<double>(now - next);
    hist.add(late_ms);
    if (late_ms > threshold_ms) {
      Stall s;
      s.start_utime = nowNs(CLOCK_REALTIME) / 1000 - static_cast<std::int64_t>(late_ms * 1e3);
      s.duration_ms = late_ms;
      s.cpu = cpus_[i];
      std::lock_guard<std::mutex> lock(mutex_);
      stalls_.push_back(s);
    }
    if (now - next > period_ns) next = now;  // resume the grid from now, no catch-up burst
  }
}

void writeStallCsvHeader(std::ostream& os) { os << "start_utime,duration_ms,cpu\n"; }

void writeStallCsvLine(std::ostream& os, const Stall& s) {
  os << s.start_utime << ',' << std::fixed << std::setprecision(3) << s.duration_ms << ',' << s.cpu
     << '\n';
  os.unsetf(std::ios::floatfield);
}

std::vector<Stall> readStallCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::string line;
  std::vector<Stall> out;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (n == 1) {
      if (line != "start_utime,duration_ms,cpu") {
        throw std::runtime_error(path + ":1: expected header start_utime,duration_ms,cpu");
      }
      continue;
    }
    if (line.empty()) continue;
    std::istringstream ls(line);
    Stall s;
    char c1 = 0, c2 = 0;
    if (!(ls >> s.start_utime >> c1 >> s.duration_ms >> c2 >> s.cpu) || c1 != ',' || c2 != ',' ||
        !std::isfinite(s.duration_ms) || s.duration_ms < 0) {
      throw std::runtime_error(path + ":" + std::to_string(n) +
                               ": expected start_utime,duration_ms,cpu");
    }
    out.push_back(s);
  }
  if (n == 0) throw std::runtime_error(path + ": empty (no header)");
  return out;
}

StallCount countStalls(const std::vector<Stall>& stalls, double min_ms) {
  StallCount c;
  for (const Stall& s : stalls) {
    c.count += s.duration_ms >= min_ms ? 1 : 0;
    c.worst_ms = std::max(c.worst_ms, s.duration_ms);
  }
  return c;
}

void reportLateness(const StallProbe& probe, std::ostream& os, JsonLine& j) {
  const auto stalls = probe.stalls();
  for (std::size_t i = 0; i < probe.cpus().size(); ++i) {
    const int cpu = probe.cpus()[i];
    const LatenessHistogram& h = probe.lateness(i);
    std::int64_t n5 = 0;
    for (const Stall& s : stalls) n5 += (s.cpu == cpu && s.duration_ms >= 5.0) ? 1 : 0;
    os << "cpu" << cpu << ": " << h.count() << " wake-ups, lateness p50 " << h.percentile(50)
       << " ms, p99 " << h.percentile(99) << " ms, p99.9 " << h.percentile(99.9) << " ms, max "
       << h.max() << " ms; stalls >= 5 ms: " << n5 << "\n";
    const std::string c = "cpu" + std::to_string(cpu);
    j.add(c + "_p50_ms", h.percentile(50)).add(c + "_p99_ms", h.percentile(99));
    j.add(c + "_p999_ms", h.percentile(99.9)).add(c + "_max_ms", h.max());
    j.add(c + "_stalls_5ms", n5);
  }
}

bool overlapsStall(const std::vector<Stall>& stalls, std::int64_t t0_utime, std::int64_t t1_utime,
                   double min_ms) {
  for (const Stall& s : stalls) {
    if (s.duration_ms < min_ms) continue;
    const std::int64_t end = s.start_utime + static_cast<std::int64_t>(s.duration_ms * 1e3);
    if (s.start_utime <= t1_utime && end >= t0_utime) return true;
  }
  return false;
}

}  // namespace pcvpc::bench
