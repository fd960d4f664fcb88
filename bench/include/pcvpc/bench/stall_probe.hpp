#pragma once
/// @file
/// Machine stall probe (cyclictest-like). One thread per CPU of the process's affinity mask,
/// pinned to it and, when allowed, at SCHED_FIFO priority above every flight node, sleeps to an
/// absolute 1 ms grid and measures how late it wakes. At the top real-time priority nothing in the
/// guest's scheduler can hold it back, so a late wake-up means the CPU itself was unavailable: a
/// non-preemptible kernel section or, on a virtual machine, the hypervisor not running the vCPU
/// (which the guest cannot see and which no scheduling choice of ours can avoid).
///
/// `pcvpc_stallprobe` runs it next to a flight and writes the stalls to a CSV; `pcvpc_bench
/// latency --stalls FILE` then tells which frames overlapped one; `pcvpc_bench stalls` measures
/// the machine alone.

#include <atomic>
#include <cmath>
#include <cstdint>
#include <iosfwd>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "pcvpc/bench/bench.hpp"

namespace pcvpc::bench {

/// One late wake-up: the CPU was unavailable for at least [start_utime, start_utime + duration].
struct Stall {
  std::int64_t start_utime = 0;  ///< expected wake-up time, CLOCK_REALTIME [us]
  double duration_ms = 0.0;      ///< wake-up lateness [ms]
  int cpu = 0;                   ///< CPU the probe thread was pinned to
};

struct StallProbeOptions {
  double period_ms = 1.0;     ///< wake-up period of each thread [ms]
  double threshold_ms = 2.0;  ///< lateness reported as a stall [ms]
  int rt_priority = 90;       ///< SCHED_FIFO priority (1..99); 0 = normal scheduling
};

/// Wake-up lateness histogram: 10 us bins up to 500 ms, then one overflow bin (max kept exactly).
class LatenessHistogram {
 public:
  void add(double ms);
  std::int64_t count() const { return count_; }
  double percentile(double p) const;  ///< p in [0, 100], bin upper edge [ms]; NaN when empty
  double max() const { return count_ ? max_ms_ : std::nan(""); }

 private:
  static constexpr double kBinMs = 0.01;
  static constexpr int kBins = 50000;
  std::vector<std::int64_t> bins_ = std::vector<std::int64_t>(kBins + 1, 0);
  std::int64_t count_ = 0;
  double max_ms_ = 0.0;
};

class StallProbe {
 public:
  explicit StallProbe(StallProbeOptions options);
  ~StallProbe();
  StallProbe(const StallProbe&) = delete;
  StallProbe& operator=(const StallProbe&) = delete;

  void start();  ///< one thread per CPU of the affinity mask
  void stop();   ///< joins the threads (each wakes within one period)

  const std::vector<int>& cpus() const { return cpus_; }
  /// All threads run at SCHED_FIFO (false: not permitted here, or rt_priority 0; the probe then
  /// also sees ordinary scheduling delays).
  bool realtime() const { return realtime_all_; }
  std::vector<Stall> stalls() const;  ///< so far, in the order they were seen (any thread)
  /// Lateness of every wake-up of the thread on cpus()[i] (valid after stop()).
  const LatenessHistogram& lateness(std::size_t i) const { return hist_[i]; }

 private:
  void run(std::size_t i);

  StallProbeOptions o_;
  std::vector<int> cpus_;
  std::vector<LatenessHistogram> hist_;
  std::vector<std::thread> threads_;
  std::atomic<bool> stop_{false};
  std::atomic<int> ready_threads_{0};
  std::atomic<int> realtime_threads_{0};
  bool realtime_all_ = false;
  mutable std::mutex mutex_;
  std::vector<Stall> stalls_;
};

/// CSV with header `start_utime,duration_ms,cpu`, one stall per line.
void writeStallCsvHeader(std::ostream& os);
void writeStallCsvLine(std::ostream& os, const Stall& s);
/// Reads such a CSV; throws std::runtime_error naming the file and line on malformed content.
std::vector<Stall> readStallCsv(const std::string& path);

/// How many stalls last at least min_ms, and the longest stall of all.
struct StallCount {
  std::int64_t count = 0;
  double worst_ms = 0.0;
};
StallCount countStalls(const std::vector<Stall>& stalls, double min_ms);

/// One line per CPU to `os` (wake-ups, lateness p50/p99/p99.9/max, stalls >= 5 ms) and the same
/// as cpu<N>_* keys in `j`; call after stop().
void reportLateness(const StallProbe& probe, std::ostream& os, JsonLine& j);

/// True when [t0_utime, t1_utime] overlaps a stall of at least min_ms.
bool overlapsStall(const std::vector<Stall>& stalls, std::int64_t t0_utime, std::int64_t t1_utime,
                   double min_ms);

}  // namespace pcvpc::bench
