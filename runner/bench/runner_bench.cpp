// pcvpc_bench lockstep [--speed V] [--seconds S]: simulated seconds per wall second of a
//   quarter-circle flight with rendering, detection, estimation and NMPC on one core.
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>

#include "pcvpc/bench/bench.hpp"
#include "pcvpc/runner/trial.hpp"

namespace {
using namespace pcvpc;

using bench::argValue;
}  // namespace

PCVPC_REGISTER_BENCH(
    lockstep,
    "lockstep throughput: quarter circle with camera + detection on one core (--speed V)") {
  bench::pinToOneCore(0);
  const double speed = std::atof(argValue(argc, argv, "--speed", "8"));
  runner::TrialConfig tc;
  tc.mission = runner::missionFor(sim::loadScenario("quarter_circle").atSpeed(speed, 1),
                                  tc.stack.controller.camera_mount);
  tc.stack.perception.nthreads = 1;
  const auto r = runner::runTrial(tc);
  std::cout << "flight: " << r.summary.toJson() << "\n";
  bench::JsonLine j;
  j.add("bench", std::string("lockstep"))
      .add("speed_mps", speed)
      .add("sim_s", r.sim_time_s)
      .add("wall_s", r.wall_time_s);
  j.add("realtime_factor", r.sim_time_s / r.wall_time_s).add("solves", r.controller_solves);
  j.add("solve_p50_ms", r.summary.solve_p50_ms.value_or(NAN)).add("success", r.summary.success);
  j.print();
  return 0;
}
