#pragma once
/// @file
/// The pcvpc_bench harness. Each benchmark is a function registered by name; it prints what it
/// likes and ends with exactly one JSON object on the last line (percentiles, never assertions).
///
///     PCVPC_REGISTER_BENCH(render, "rendering one 640x480 frame") {
///       pcvpc::bench::Samples ms;
///       ... ms.add(elapsed_ms);
///       pcvpc::bench::JsonLine j;
///       j.add("p50_ms", ms.percentile(50)).add("p99_ms", ms.percentile(99));
///       j.print();
///       return 0;
///     }
///
/// Benchmarks take their own arguments (argv after the name), e.g. `pcvpc_bench latency --log F`.

#include <chrono>
#include <cstdint>
#include <cstring>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace pcvpc::bench {

using BenchFn = std::function<int(int argc, char** argv)>;

/// The value after `flag` among a benchmark's arguments, else `fallback`.
inline const char* argValue(int argc, char** argv, const char* flag, const char* fallback) {
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], flag) == 0) return argv[i + 1];
  }
  return fallback;
}

struct BenchEntry {
  std::string description;
  BenchFn fn;
};

/// The global registry (name -> entry).
std::map<std::string, BenchEntry>& benchRegistry();

struct BenchRegistrar {
  BenchRegistrar(const std::string& name, const std::string& description, BenchFn fn) {
    benchRegistry()[name] = BenchEntry{description, std::move(fn)};
  }
};

/// Collected samples with percentiles (nearest-rank on the sorted samples).
class Samples {
 public:
  void add(double v) { v_.push_back(v); }
  std::size_t size() const { return v_.size(); }
  double percentile(double p) const;  ///< p in [0, 100]; NaN when empty
  double max() const;
  double mean() const;
  const std::vector<double>& values() const { return v_; }

 private:
  std::vector<double> v_;
};

/// Builds a one-line JSON object.
class JsonLine {
 public:
  JsonLine& add(const std::string& key, double v);
  JsonLine& add(const std::string& key, std::int64_t v);
  JsonLine& add(const std::string& key, int v) { return add(key, static_cast<std::int64_t>(v)); }
  JsonLine& add(const std::string& key, const std::string& v);
  JsonLine& add(const std::string& key, bool v);
  JsonLine& addRaw(const std::string& key, const std::string& json);
  std::string str() const { return "{" + body_ + "}"; }
  void print() const;  ///< prints str() + newline to stdout

 private:
  std::string body_;
};

/// Peak resident set size of this process [MB] (VmHWM).
double peakRssMb();

/// Pins the calling thread to one core (benchmarks are "one core"); returns false when impossible.
bool pinToOneCore(int core = 0);

/// Monotonic stopwatch.
class Stopwatch {
 public:
  Stopwatch() : t0_(std::chrono::steady_clock::now()) {}
  double elapsedMs() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0_)
        .count();
  }
  double elapsedUs() const { return elapsedMs() * 1e3; }
  void reset() { t0_ = std::chrono::steady_clock::now(); }

 private:
  std::chrono::steady_clock::time_point t0_;
};

}  // namespace pcvpc::bench

#define PCVPC_BENCH_CONCAT2(a, b) a##b
#define PCVPC_BENCH_CONCAT(a, b) PCVPC_BENCH_CONCAT2(a, b)
#define PCVPC_REGISTER_BENCH(name, description)                                           \
  static int PCVPC_BENCH_CONCAT(pcvpc_bench_fn_, name)(int argc, char** argv);            \
  static const ::pcvpc::bench::BenchRegistrar PCVPC_BENCH_CONCAT(pcvpc_bench_reg_, name)( \
      #name, description, &PCVPC_BENCH_CONCAT(pcvpc_bench_fn_, name));                    \
  static int PCVPC_BENCH_CONCAT(pcvpc_bench_fn_, name)([[maybe_unused]] int argc,         \
                                                       [[maybe_unused]] char** argv)
