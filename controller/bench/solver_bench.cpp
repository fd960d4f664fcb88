// pcvpc_bench solver: per-step PCVPC solve time over a closed-loop quarter-circle flight at 8 m/s
// on the prediction model (ideal estimate at 100 Hz, one solve per estimate, 20 Hz playback),
// one core. Runs the default algorithm (SLSQP + Gauss–Newton preconditioner) and CCSAQ on the same
// flight. Options: --speed V [m/s], --passes P, --algorithms a,b,... (first one = the headline).
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "model_loop.hpp"
#include "pcvpc/bench/bench.hpp"

namespace {

using pcvpc::controller::ControllerNode;
using pcvpc::controller::ControllerParams;
using pcvpc::controller::Vec3;

struct FlightStats {
  pcvpc::bench::Samples ms, evals;
  double max_err_m = 0, rms_err_m = 0, max_abs_sx = 0, max_abs_sy = 0, dz_max_m = 0;
  long fov_exits = 0, failures = 0, failsafe_ticks = 0;
};

FlightStats fly(const std::string& algorithm, double speed, int passes) {
  ControllerParams p;
  p.solver.algorithm = algorithm;
  p.mission.type = "trajectory";
  p.mission.trajectory = "arc";  // the default arc: the paper's quarter circle
  p.mission.speed_mps = speed;
  p.mission.passes = passes;
  p.max_solve_rate_hz = 100.0;  // one solve per estimate
  ControllerNode node(p);
  const pcvpc::model::Trajectory& traj = *node.mpc().referenceGenerator().trajectory();
  const auto s0 = traj.sample(0.0);
  pcvpc::controller::bench::LoopOptions opt;
  opt.duration_s = traj.duration() + 0.5;
  // The path is relative to the landmark: fly with the landmark at the origin.
  const auto res = pcvpc::controller::bench::flyOnModel(node, s0.p_w, s0.yaw, Vec3::Zero(), opt);
  FlightStats st;
  for (const auto& s : res.solves) {
    st.ms.add(s.solve_ms);
    st.evals.add(s.evaluations);
  }
  double se = 0;
  for (const auto& s : res.samples) {
    const double e = (s.p_w - traj.sample(s.t_s).p_w).norm();
    st.max_err_m = std::max(st.max_err_m, e);
    se += e * e;
    st.max_abs_sx = std::max(st.max_abs_sx, std::abs(s.s_c.x()));
    st.max_abs_sy = std::max(st.max_abs_sy, std::abs(s.s_c.y()));
    st.dz_max_m = std::max(st.dz_max_m, std::abs(s.p_w.z() - s0.p_w.z()));
    if (!s.in_front || std::abs(s.s_c.x()) > 1.19 || std::abs(s.s_c.y()) > 0.89) ++st.fov_exits;
    if (s.mode == pcvpc::control_cmd_t::MODE_FAILSAFE) ++st.failsafe_ticks;
  }
  st.rms_err_m = std::sqrt(se / std::max<std::size_t>(1, res.samples.size()));
  st.failures = res.failures;
  return st;
}

}  // namespace

PCVPC_REGISTER_BENCH(solver, "PCVPC solve time, closed-loop quarter circle at 8 m/s on the model") {
  double speed = 8.0;
  int passes = 4;
  std::vector<std::string> algorithms{"slsqp", "ccsaq"};
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--speed")) speed = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--passes")) passes = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--algorithms")) {
      algorithms.clear();
      std::stringstream ss(argv[i + 1]);
      std::string a;
      while (std::getline(ss, a, ',')) algorithms.push_back(a);
    }
  }
  const bool pinned = pcvpc::bench::pinToOneCore(0);
  pcvpc::bench::JsonLine j;
  j.add("speed_mps", speed).add("passes", passes).add("pinned", pinned);
  for (std::size_t a = 0; a < algorithms.size(); ++a) {
    const FlightStats st = fly(algorithms[a], speed, passes);
    std::printf(
        "%-13s steps %zu  solve ms p50 %.3f p90 %.3f p99 %.3f max %.3f  evals p50 %.0f p99 %.0f | "
        "track max %.2f m rms %.2f m, |s| max (%.2f, %.2f), dz max %.2f m, fov exits %ld, "
        "failures %ld, failsafe %ld\n",
        algorithms[a].c_str(), st.ms.size(), st.ms.percentile(50), st.ms.percentile(90),
        st.ms.percentile(99), st.ms.max(), st.evals.percentile(50), st.evals.percentile(99),
        st.max_err_m, st.rms_err_m, st.max_abs_sx, st.max_abs_sy, st.dz_max_m, st.fov_exits,
        st.failures, st.failsafe_ticks);
    const std::string pre = a == 0 ? "" : algorithms[a] + "_";
    if (a == 0)
      j.add("algorithm", algorithms[a]).add("steps", static_cast<std::int64_t>(st.ms.size()));
    j.add(pre + "p50_ms", st.ms.percentile(50))
        .add(pre + "p99_ms", st.ms.percentile(99))
        .add(pre + "max_ms", st.ms.max())
        .add(pre + "iterations_p50", st.evals.percentile(50))
        .add(pre + "track_max_m", st.max_err_m)
        .add(pre + "fov_exits", static_cast<std::int64_t>(st.fov_exits))
        .add(pre + "failures", static_cast<std::int64_t>(st.failures));
  }
  j.print();
  return 0;
}
