#include "pcvpc/experiments/parallel_trials.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

namespace pcvpc::experiments {

using evaluation::FlightEvaluator;

std::string formatDuration(double seconds) {
  const int t = static_cast<int>(std::round(std::max(0.0, seconds)));
  std::ostringstream o;
  if (t >= 60) o << t / 60 << "m";
  o << std::setw(t >= 60 ? 2 : 1) << std::setfill('0') << t % 60 << "s";
  return o.str();
}

namespace {

/// Progress line: a bar on a terminal (rewritten in place), plain lines otherwise. `failed`
/// counts the trials whose FlightSummary::success is false: the verdict the summaries count.
std::string progressLine(const std::string& label, int done, int n, int failed, double elapsed_s,
                         bool tty, bool final) {
  const double eta = done > 0 ? elapsed_s / done * (n - done) : 0.0;
  std::ostringstream o;
  if (tty) {
    const int width = 30, fill = n > 0 ? width * done / n : width;
    o << "\r" << label << " [" << std::string(static_cast<std::size_t>(fill), '#')
      << std::string(static_cast<std::size_t>(width - fill), '.') << "] " << done << "/" << n
      << " failed " << failed << "  elapsed " << formatDuration(elapsed_s) << "  ETA "
      << formatDuration(eta) << "   ";
    if (final) o << "\n";
  } else {
    o << label << ": " << done << "/" << n << " trials done, " << failed << " failed, elapsed "
      << formatDuration(elapsed_s) << ", ETA " << formatDuration(eta) << "\n";
  }
  return o.str();
}

runner::TrialOutcome runGuarded(const runner::TrialConfig& config) {
  runner::TrialOutcome r;
  try {
    // Hundreds of trials: the progress line, not every trial's arming and failsafe lines.
    runner::TrialConfig quiet = config;
    quiet.controller_log = false;
    r = runner::runTrial(quiet);
  } catch (const std::exception& e) {
    r.summary.scenario = config.mission.eval.scenario;
    r.summary.kind = config.mission.eval.kind;
    r.summary.success = false;
    r.summary.reason = std::string("trial threw: ") + e.what();
    r.evaluator = std::make_shared<FlightEvaluator>(config.mission.eval);
  }
  return r;
}

}  // namespace

std::vector<runner::TrialOutcome> runTrials(const std::vector<runner::TrialConfig>& configs,
                                            int jobs, const std::string& label) {
  return runTrials(
      configs.size(), [&](std::size_t k) { return configs[k]; }, nullptr, jobs, label);
}

std::vector<runner::TrialOutcome> runTrials(
    std::size_t n_trials, const std::function<runner::TrialConfig(std::size_t k)>& config_of,
    const std::function<void(std::size_t k, const runner::TrialConfig&,
                             const runner::TrialOutcome&)>& after,
    int jobs, const std::string& label) {
  std::vector<runner::TrialOutcome> out(n_trials);
  std::atomic<std::size_t> next{0};
  int done = 0, failed = 0;  // guarded by mu
  std::exception_ptr error;  // guarded by mu: the first exception of config_of or after
  std::mutex mu;
  const bool tty = isatty(2) != 0;
  const int n = static_cast<int>(n_trials);
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  auto worker = [&] {
    while (true) {
      const std::size_t i = next.fetch_add(1);
      if (i >= n_trials) return;
      runner::TrialOutcome r;
      try {
        const runner::TrialConfig config = config_of(i);
        r = runGuarded(config);
        if (after) after(i, config, r);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!error) error = std::current_exception();
        next = n_trials;  // no further trials: the campaign cannot be completed
        return;
      }
      std::lock_guard<std::mutex> lock(mu);
      out[i] = std::move(r);
      if (!out[i].summary.success) ++failed;
      ++done;
      std::cerr << progressLine(label, done, n, failed, elapsed(), tty, false) << std::flush;
    }
  };
  const int n_threads = std::max(1, std::min<int>(jobs, n));
  std::vector<std::thread> pool;
  for (int t = 0; t < n_threads; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  if (tty) std::cerr << progressLine(label, done, n, failed, elapsed(), tty, true) << std::flush;
  return out;
}

}  // namespace pcvpc::experiments
