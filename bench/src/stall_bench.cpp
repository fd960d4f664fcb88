// pcvpc_bench stalls [--seconds S]: this machine's CPU availability with nothing else to do: one
// SCHED_FIFO probe thread per CPU wakes every 1 ms and measures how late (pcvpc/bench/
// stall_probe.hpp). The baseline for reading real-time latency results (pcvpc_bench latency).
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <thread>

#include "pcvpc/bench/bench.hpp"
#include "pcvpc/bench/stall_probe.hpp"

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
  pcvpc::bench::StallProbe probe(pcvpc::bench::StallProbeOptions{});
  probe.start();
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  probe.stop();
  const auto stalls = probe.stalls();
  pcvpc::bench::JsonLine j;
  j.add("bench", std::string("stalls")).add("seconds", seconds).add("realtime", probe.realtime());
  pcvpc::bench::reportLateness(probe, std::cout, j);
  const auto c5 = pcvpc::bench::countStalls(stalls, 5.0);
  const auto c25 = pcvpc::bench::countStalls(stalls, 25.0);
  std::cout << (probe.realtime() ? "SCHED_FIFO" : "normal scheduling (SCHED_FIFO not permitted)")
            << "; stalls >= 5 ms: " << c5.count << " (" << c5.count / seconds
            << " /s), >= 25 ms: " << c25.count << ", worst " << c5.worst_ms << " ms\n";
  j.add("stalls_5ms_per_s", c5.count / seconds).add("stalls_25ms", c25.count);
  j.add("max_ms", c5.worst_ms);
  j.print();
  return 0;
}
