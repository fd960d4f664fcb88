// pcvpc_bench stalls [--seconds S]: this machine's CPU availability with nothing else to do: one
// SCHED_FIFO probe thread per CPU wakes every 1 ms and measures how late (pcvpc/tools/
// stall_probe.hpp). The baseline for reading real-time latency results (pcvpc_bench latency).
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <thread>

#include "pcvpc/tools/bench.hpp"
#include "pcvpc/tools/stall_probe.hpp"

PCVPC_REGISTER_BENCH(
    stalls, "machine stall probe: wake-up lateness of a SCHED_FIFO thread per CPU (--seconds S)") {
  double seconds = 10.0;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--seconds") == 0) seconds = std::atof(argv[i + 1]);
  }
  if (!(seconds > 0.0)) {
    std::cerr << "usage: pcvpc_bench stalls [--seconds S]  (S > 0)" << std::endl;
    return 2;
  }
  pcvpc::tools::StallProbe probe(pcvpc::tools::StallProbeOptions{});
  probe.start();
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  probe.stop();
  const auto stalls = probe.stalls();
  pcvpc::tools::JsonLine j;
  j.add("bench", std::string("stalls")).add("seconds", seconds).add("realtime", probe.realtime());
  double worst = 0.0;
  std::int64_t n5 = 0, n25 = 0;
  for (const auto& s : stalls) {
    n5 += s.duration_ms >= 5.0;
    n25 += s.duration_ms >= 25.0;
  }
  for (std::size_t i = 0; i < probe.cpus().size(); ++i) {
    const auto& h = probe.lateness(i);
    std::cout << "cpu" << probe.cpus()[i] << ": " << h.count() << " wake-ups, lateness p50 "
              << h.percentile(50) << " ms, p99 " << h.percentile(99) << " ms, p99.9 "
              << h.percentile(99.9) << " ms, max " << h.max() << " ms\n";
    const std::string c = "cpu" + std::to_string(probe.cpus()[i]);
    j.add(c + "_p50_ms", h.percentile(50)).add(c + "_p99_ms", h.percentile(99));
    j.add(c + "_p999_ms", h.percentile(99.9)).add(c + "_max_ms", h.max());
    worst = std::max(worst, h.max());
  }
  std::cout << (probe.realtime() ? "SCHED_FIFO" : "normal scheduling (SCHED_FIFO not permitted)")
            << "; stalls >= 5 ms: " << n5 << " (" << n5 / seconds << " /s), >= 25 ms: " << n25
            << ", worst " << worst << " ms\n";
  j.add("stalls_5ms_per_s", n5 / seconds).add("stalls_25ms", n25).add("max_ms", worst);
  j.print();
  return 0;
}
