#include "pcvpc/transport/lcm_binding.hpp"

#include <sched.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <ctime>
#include <iostream>
#include <stdexcept>
#include <string>
#include <utility>

#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"

namespace pcvpc::transport {
namespace {
volatile bool g_stop = false;
void onSignal(int) { g_stop = true; }
}  // namespace

void LcmSubscriptions::Entry::onMessage(const lcm::ReceiveBuffer* rbuf, const std::string&) {
  handler(rbuf->data, static_cast<int>(rbuf->data_size), rbuf->recv_utime);
}

void LcmSubscriptions::subscribe(const std::string& channel, Handler handler) {
  auto entry = std::make_unique<Entry>();
  entry->handler = std::move(handler);
  // LCM treats the channel as a regex; anchor it so "TAG" does not also match "TAGS".
  subs_[channel] = lcm_->subscribe("^" + channel + "$", &Entry::onMessage, entry.get());
  entries_[channel] = std::move(entry);
}

LcmSubscriptions::~LcmSubscriptions() {
  for (auto& kv : subs_) lcm_->unsubscribe(kv.second);
}

const volatile bool& installStopFlag() {
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  return g_stop;
}

bool setRealtimePriority(int priority, const std::string& who) {
  if (priority < 0 || priority > 99) {
    throw std::invalid_argument("--rt-priority " + std::to_string(priority) + ": allowed 0..99");
  }
  if (priority == 0) return false;
  sched_param sp{};
  sp.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
    std::cerr << who << ": SCHED_FIFO " << priority << " not permitted (" << std::strerror(errno)
              << "); running with normal scheduling" << std::endl;
    return false;
  }
  std::cerr << who << ": SCHED_FIFO priority " << priority << std::endl;
  return true;
}

std::int64_t wallUtime() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

int spinLcm(lcm::LCM& lcm, std::int64_t period_us, const std::function<void(std::int64_t)>& tick,
            const std::function<void()>& after_handle) {
  const volatile bool& stop = installStopFlag();
  std::int64_t next = wallUtime();
  while (!stop) {
    const std::int64_t now = wallUtime();
    if (now >= next) {
      tick(now);
      next += period_us;
      if (next < now) next = now + period_us;  // fell behind: skip, do not burst
      continue;
    }
    const int wait_ms = static_cast<int>((next - now + 999) / 1000);
    // A signal interrupts select() and handleTimeout returns -1: that is a stop, not a failure.
    if (lcm.handleTimeout(wait_ms) < 0) return stop ? 0 : 1;
    if (after_handle) after_handle();
  }
  return 0;
}

namespace {

/// Runs one of the node's handlers; an exception it throws is counted and reported (at most once
/// a second), never allowed to end the process. Decoding itself cannot throw (decodeChecked);
/// this guards the node's logic (OpenCV, Eigen, the solver) against inputs nobody foresaw.
class HandlerGuard {
 public:
  explicit HandlerGuard(std::string who) : who_(std::move(who)) {}
  template <class F>
  void run(const char* what, F&& f) {
    try {
      f();
    } catch (const std::exception& e) {
      report(what, e.what());
    } catch (...) {
      report(what, "unknown exception");
    }
  }
  std::int64_t errors() const { return errors_; }

 private:
  void report(const char* what, const char* msg) {
    ++errors_;
    const std::int64_t now = wallUtime();
    if (now - last_report_utime_ < 1000000) return;
    last_report_utime_ = now;
    std::cerr << who_ << ": " << what << " threw (" << msg << "); input dropped, " << errors_
              << " so far" << std::endl;
  }

  std::string who_;
  std::int64_t errors_ = 0;
  std::int64_t last_report_utime_ = 0;
};

}  // namespace

int runNodeOverLcm(Node& node, const std::string& lcm_url) {
  lcm::LCM lcm(lcm_url);
  if (!lcm.good()) {
    std::cerr << node.name() << ": cannot open LCM at " << lcm_url << std::endl;
    return 1;
  }
  LcmPublisher pub(&lcm);
  LcmSubscriptions subs(&lcm);
  HandlerGuard guard(node.name());
  // Latest-only channels: a payload waits in `latest` until LCM's queue is drained, so only the
  // newest one is handled.
  const auto latest_only = node.latestOnlyChannels();
  std::map<std::string, std::vector<std::uint8_t>> latest;
  for (const std::string& ch : node.inputChannels()) {
    const bool conflate =
        std::find(latest_only.begin(), latest_only.end(), ch) != latest_only.end();
    subs.subscribe(
        ch, [&node, &pub, &guard, &latest, ch, conflate](const void* data, int size, std::int64_t) {
          if (conflate) {
            const auto* p = static_cast<const std::uint8_t*>(data);
            latest[ch].assign(p, p + size);
            return;
          }
          guard.run("receive", [&] { node.receive(ch, data, size, wallUtime(), pub); });
        });
  }
  auto flushLatest = [&] {
    if (latest.empty()) return;
    while (lcm.handleTimeout(0) > 0) {  // drain what is queued: keep only the newest
    }
    auto pending = std::move(latest);
    latest.clear();
    for (auto& kv : pending) {
      guard.run("receive", [&] {
        node.receive(kv.first, kv.second.data(), static_cast<int>(kv.second.size()), wallUtime(),
                     pub);
      });
    }
  };
  const std::int64_t period = node.tickPeriodUs() > 0 ? node.tickPeriodUs() : 100000;
  std::int64_t next_health = wallUtime();
  std::cerr << node.name() << ": running on " << lcm_url << std::endl;
  const int rc = spinLcm(
      lcm, period,
      [&](std::int64_t now) {
        if (node.tickPeriodUs() > 0) guard.run("tick", [&] { node.tick(now, pub); });
        if (now >= next_health) {
          pub.publish(kNodeHealth, makeHealth(now, node.name(), node.counters(), guard.errors()));
          next_health = now + 1000000;
        }
      },
      flushLatest);
  std::cerr << node.name() << ": stopped; inputs accepted " << node.counters().received
            << ", dropped " << node.counters().dropped() << std::endl;
  return rc;
}

}  // namespace pcvpc::transport
