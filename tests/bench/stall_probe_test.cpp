// The machine stall probe: histogram percentiles against exact percentiles, the CSV format, the
// overlap test against brute force, and detection of a stall we inject ourselves (SIGSTOP of the
// probe process for a known time: it cannot run, exactly as when a vCPU is not scheduled).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sched.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <thread>

#include "pcvpc/bench/bench.hpp"
#include "pcvpc/bench/stall_probe.hpp"

namespace pcvpc::bench {
namespace {

std::int64_t wallUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

TEST(LatenessHistogram, PercentilesMatchExactOnesWithinOneBin) {
  std::mt19937 rng(3);
  std::exponential_distribution<double> d(2.0);  // mean 0.5 ms, long tail
  LatenessHistogram h;
  Samples s;
  for (int i = 0; i < 20000; ++i) {
    const double v = d(rng);
    h.add(v);
    s.add(v);
  }
  for (double p : {1.0, 50.0, 90.0, 99.0, 99.9, 100.0}) {
    EXPECT_NEAR(h.percentile(p), s.percentile(p), 0.0100001) << p;
    EXPECT_GE(h.percentile(p), s.percentile(p)) << "bin upper edge: " << p;
  }
  EXPECT_DOUBLE_EQ(h.max(), s.max());
  h.add(900.0);  // beyond the binned range: the maximum is still exact
  EXPECT_DOUBLE_EQ(h.max(), 900.0);
  EXPECT_DOUBLE_EQ(h.percentile(100), 900.0);
  EXPECT_TRUE(std::isnan(LatenessHistogram().percentile(50)));
}

TEST(StallCsv, RoundTripsAndRejectsMalformedLinesNamingThem) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("pcvpc_stall_csv_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "stalls.csv").string();
  const std::vector<Stall> in = {{1797000000000000, 2.5, 0}, {1797000000100000, 87.125, 1}};
  {
    std::ofstream f(path);
    writeStallCsvHeader(f);
    for (const auto& s : in) writeStallCsvLine(f, s);
  }
  const auto out = readStallCsv(path);
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    EXPECT_EQ(out[i].start_utime, in[i].start_utime);
    EXPECT_DOUBLE_EQ(out[i].duration_ms, in[i].duration_ms);
    EXPECT_EQ(out[i].cpu, in[i].cpu);
  }
  std::ofstream(path, std::ios::app) << "17970,abc,1\n";
  try {
    readStallCsv(path);
    FAIL() << "malformed line accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":4:"), std::string::npos) << e.what();
  }
  std::ofstream(path) << "time,ms\n";
  EXPECT_THROW(readStallCsv(path), std::runtime_error);
  std::filesystem::remove_all(dir);
}

TEST(OverlapsStall, AgreesWithBruteForceOverAGrid) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<std::int64_t> start(0, 1000000);
  std::uniform_real_distribution<double> dur(0.0, 40.0);
  std::vector<Stall> stalls;
  for (int i = 0; i < 30; ++i) stalls.push_back({start(rng), dur(rng), i % 2});
  std::int64_t n5 = 0;
  double worst = 0.0;
  for (const auto& s : stalls) {
    if (s.duration_ms >= 5.0) ++n5;
    if (s.duration_ms > worst) worst = s.duration_ms;
  }
  EXPECT_EQ(countStalls(stalls, 5.0).count, n5);
  EXPECT_DOUBLE_EQ(countStalls(stalls, 5.0).worst_ms, worst);
  EXPECT_EQ(countStalls({}, 5.0).count, 0);
  for (int k = 0; k < 2000; ++k) {
    const std::int64_t t0 = start(rng),
                       t1 = t0 + std::uniform_int_distribution<std::int64_t>(0, 60000)(rng);
    bool brute = false;
    for (const auto& s : stalls) {
      if (s.duration_ms < 5.0) continue;
      // Any microsecond of [t0, t1] inside the stall?
      const std::int64_t end = s.start_utime + static_cast<std::int64_t>(s.duration_ms * 1e3);
      for (std::int64_t t = t0; t <= t1 && !brute; t += 1) brute = t >= s.start_utime && t <= end;
    }
    EXPECT_EQ(overlapsStall(stalls, t0, t1, 5.0), brute) << t0 << " " << t1;
  }
}

TEST(StallProbeProcess, ReportsAStallWeInjectOnEveryCpuWithItsDuration) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("pcvpc_stallprobe_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string csv = (dir / "stalls.csv").string();
  const std::string bin = std::string(PCVPC_BINARY_DIR) + "/bin/pcvpc_stallprobe";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    dup2(null, 1);
    dup2(null, 2);
    execl(bin.c_str(), bin.c_str(), "--out", csv.c_str(), "--threshold-ms", "20",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  // Running once the header is written and the threads had time to start.
  for (int i = 0; i < 500 && !(std::filesystem::exists(csv) && std::filesystem::file_size(csv) > 0);
       ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  constexpr double kStopMs = 300.0;
  const std::int64_t t_stop = wallUs();
  ASSERT_EQ(kill(pid, SIGSTOP), 0);
  std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(kStopMs));
  const std::int64_t t_cont = wallUs();
  ASSERT_EQ(kill(pid, SIGCONT), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << status;
  EXPECT_EQ(WEXITSTATUS(status), 0);

  const auto stalls = readStallCsv(csv);
  std::set<int> cpus_hit;
  for (const auto& s : stalls) {
    // The injected one: it covers the whole stop window (give the clocks 5 ms).
    const std::int64_t end = s.start_utime + static_cast<std::int64_t>(s.duration_ms * 1e3);
    if (s.start_utime <= t_stop + 5000 && end >= t_cont - 5000) {
      EXPECT_GE(s.duration_ms, kStopMs - 10.0);
      cpus_hit.insert(s.cpu);
    }
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  ASSERT_EQ(sched_getaffinity(0, sizeof(set), &set), 0);
  EXPECT_EQ(static_cast<int>(cpus_hit.size()), CPU_COUNT(&set))
      << stalls.size() << " stalls recorded";
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pcvpc::bench
