// pcvpc_bench solver: per-step PCVPC solve time over a closed-loop quarter-circle flight at 8 m/s
// on the prediction model (ideal estimate at 100 Hz, one solve per estimate, 20 Hz playback),
// one core. Runs the real-time iteration (`rti`) and SLSQP + Gauss–Newton preconditioner on the
// same flight and prints, per mode, the preparation (rti: before the estimate), the feedback
// (estimate to plan) and their sum per step, fallback steps included, and the optimality gap of
// each step's plan against a fully converged SLSQP solve of the same problem (same x_0, body
// rate and reference; maxeval 500, tight tolerances, every row), computed after the flight so the
// oracle does not disturb the timing. Options: --speed V [m/s], --passes P,
// --algorithms a,b,... (first one = the headline), --gap-every K (oracle on every K-th step).
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "model_loop.hpp"
#include "pcvpc/bench/bench.hpp"
#include "pcvpc/controller/ocp_solver.hpp"
#include "pcvpc/controller/rti_solver.hpp"

namespace {

using pcvpc::controller::ControllerNode;
using pcvpc::controller::ControllerParams;
using pcvpc::controller::Vec3;

// What the oracle needs to pose a step's problem again.
struct StepRecord {
  pcvpc::controller::State x0;
  Vec3 omega0;
  double mission_time_s = 0;
  Eigen::VectorXd u;
  bool cold = false;
};

struct FlightStats {
  pcvpc::bench::Samples prep_ms, feedback_ms, total_ms, evals, gap, infeasible_gap;
  double max_err_m = 0, rms_err_m = 0, max_abs_sx = 0, max_abs_sy = 0, dz_max_m = 0;
  long fov_exits = 0, failures = 0, failsafe_ticks = 0, fallbacks = 0, infeasible_plans = 0;
  long prepared_ahead = 0, discarded = 0, gap_steps = 0;
  long projected = 0;  // rti: steps with a feasibility projection after the QP
};

ControllerParams benchParams(const std::string& algorithm, double speed, int passes) {
  ControllerParams p;
  p.solver.algorithm = algorithm;
  p.mission.type = "trajectory";
  p.mission.trajectory = "arc";  // the default arc: the paper's quarter circle
  p.mission.speed_mps = speed;
  p.mission.passes = passes;
  p.max_solve_rate_hz = 100.0;  // one solve per estimate
  return p;
}

// Relative optimality gaps (J_step − J_conv) / J_conv of the recorded steps; steps whose plan
// violates the FOV constraint beyond fov_tolerance are counted and their gap kept apart.
void optimalityGaps(const ControllerParams& p, const std::vector<StepRecord>& steps, int every,
                    FlightStats* st) {
  using namespace pcvpc::controller;
  OcpProblem problem(p.ocp, p.camera_mount);
  const ReferenceGenerator refgen(p.mission, p.camera_mount);
  SolverParams sp = p.solver;
  sp.algorithm = "slsqp";
  sp.maxeval = 500;
  sp.cold_maxeval = 500;
  sp.ftol_rel = 1e-12;
  sp.xtol_abs = 1e-10;
  sp.screen_fov_margin = -1.0;  // every row
  sp.screen_bound_fraction = -1.0;
  sp.screen_max_rounds = 1;
  NloptOcpSolver oracle(NloptOcpSolver::Algorithm::kSlsqp, sp, problem.numVariables(),
                        problem.numFovConstraints());
  Eigen::VectorXd u;
  for (std::size_t i = 0; i < steps.size(); i += static_cast<std::size_t>(every)) {
    const StepRecord& s = steps[i];
    if (s.cold ||
        !refgen.generate(s.mission_time_s, problem.horizon(), problem.dt(), &problem.reference())) {
      continue;
    }
    problem.referenceChanged();
    problem.setInitialState(s.x0);
    problem.setInitialRate(s.omega0);
    const double j_step = problem.cost(s.u.data(), nullptr);
    const bool feasible = problem.maxFovViolation(s.u.data()) <= p.solver.fov_tolerance;
    u = s.u;
    const SolveResult r = oracle.solve(problem, u, true);
    if (!r.usable() || !(problem.maxFovViolation(u.data()) <= p.solver.fov_tolerance)) continue;
    const double j_conv = problem.cost(u.data(), nullptr);
    const double gap = (j_step - j_conv) / std::max(j_conv, 1e-12);
    ++st->gap_steps;
    (feasible ? st->gap : st->infeasible_gap).add(gap);
  }
}

FlightStats fly(const std::string& algorithm, double speed, int passes, int gap_every) {
  const ControllerParams p = benchParams(algorithm, speed, passes);
  ControllerNode node(p);
  const pcvpc::model::Trajectory& traj = *node.mpc().referenceGenerator().trajectory();
  const auto s0 = traj.sample(0.0);
  pcvpc::controller::bench::LoopOptions opt;
  opt.duration_s = traj.duration() + 0.5;
  FlightStats st;
  std::vector<StepRecord> steps;
  std::int64_t last_plan = -1;
  const auto record = [&](double) {
    const pcvpc::controller::Plan& plan = node.mpc().plan();
    if (!plan.valid || !plan.reference_valid || plan.estimate_utime == last_plan) return;
    last_plan = plan.estimate_utime;
    const double prep = plan.prepare_ms;
    st.prep_ms.add(prep);
    st.feedback_ms.add(plan.solve_ms);
    st.total_ms.add(plan.solve_ms + (plan.prepared_ahead ? prep : 0.0));
    st.evals.add(plan.evaluations);
    st.prepared_ahead += plan.prepared_ahead ? 1 : 0;
    st.fallbacks += plan.fallback ? 1 : 0;
    st.infeasible_plans += plan.max_violation > p.solver.fov_tolerance ? 1 : 0;
    if (const auto* rti =
            dynamic_cast<const pcvpc::controller::RtiOcpSolver*>(&node.mpc().solver()))
      st.projected += rti->lastStats().corrections > 0 ? 1 : 0;
    StepRecord r;
    r.x0 = plan.x[0];
    r.omega0 = plan.omega0;
    r.mission_time_s = plan.mission_time_s;
    r.u.resize(pcvpc::controller::kNu * plan.horizon);
    for (int k = 0; k < plan.horizon; ++k) r.u.segment<4>(4 * k) = plan.u[k];
    r.cold = plan.cold_start;
    steps.push_back(r);
  };
  // The path is relative to the landmark: fly with the landmark at the origin.
  const auto res =
      pcvpc::controller::bench::flyOnModel(node, s0.p_w, s0.yaw, Vec3::Zero(), opt, record);
  st.discarded = node.mpc().discardedPreparations();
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
  if (gap_every > 0) optimalityGaps(p, steps, gap_every, &st);
  return st;
}

}  // namespace

PCVPC_REGISTER_BENCH(solver, "PCVPC solve time, closed-loop quarter circle at 8 m/s on the model") {
  double speed = 8.0;
  int passes = 4;
  int gap_every = 1;
  std::vector<std::string> algorithms{"rti", "slsqp"};
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--speed")) speed = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--passes")) passes = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--gap-every")) gap_every = std::atoi(argv[i + 1]);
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
    const FlightStats st = fly(algorithms[a], speed, passes, gap_every);
    std::printf(
        "%-13s steps %zu  prep ms p50 %.3f p99 %.3f | feedback ms p50 %.3f p90 %.3f p99 %.3f | "
        "total ms p50 %.3f p90 %.3f p99 %.3f max %.3f  evals p50 %.0f p99 %.0f\n"
        "%-13s prepared ahead %ld, discarded %ld, fallbacks %ld, plans over fov_tolerance %ld, "
        "feasibility projections %ld | "
        "gap (%ld steps) median %.3f%% p99 %.3f%% max %.3f%% | track max %.2f m rms %.2f m, "
        "|s| max (%.2f, %.2f), dz max %.2f m, fov exits %ld, failures %ld, failsafe %ld\n",
        algorithms[a].c_str(), st.total_ms.size(), st.prep_ms.percentile(50),
        st.prep_ms.percentile(99), st.feedback_ms.percentile(50), st.feedback_ms.percentile(90),
        st.feedback_ms.percentile(99), st.total_ms.percentile(50), st.total_ms.percentile(90),
        st.total_ms.percentile(99), st.total_ms.max(), st.evals.percentile(50),
        st.evals.percentile(99), "", st.prepared_ahead, st.discarded, st.fallbacks,
        st.infeasible_plans, st.projected, st.gap_steps, 100.0 * st.gap.percentile(50),
        100.0 * st.gap.percentile(99), 100.0 * st.gap.max(), st.max_err_m, st.rms_err_m,
        st.max_abs_sx, st.max_abs_sy, st.dz_max_m, st.fov_exits, st.failures, st.failsafe_ticks);
    const std::string pre = a == 0 ? "" : algorithms[a] + "_";
    if (a == 0)
      j.add("algorithm", algorithms[a]).add("steps", static_cast<std::int64_t>(st.total_ms.size()));
    j.add(pre + "p50_ms", st.total_ms.percentile(50))
        .add(pre + "p99_ms", st.total_ms.percentile(99))
        .add(pre + "max_ms", st.total_ms.max())
        .add(pre + "prepare_p50_ms", st.prep_ms.percentile(50))
        .add(pre + "prepare_p99_ms", st.prep_ms.percentile(99))
        .add(pre + "feedback_p50_ms", st.feedback_ms.percentile(50))
        .add(pre + "feedback_p99_ms", st.feedback_ms.percentile(99))
        .add(pre + "gap_median", st.gap.percentile(50))
        .add(pre + "gap_p99", st.gap.percentile(99))
        .add(pre + "infeasible_plans", static_cast<std::int64_t>(st.infeasible_plans))
        .add(pre + "fallbacks", static_cast<std::int64_t>(st.fallbacks))
        .add(pre + "projected_steps", static_cast<std::int64_t>(st.projected))
        .add(pre + "iterations_p50", st.evals.percentile(50))
        .add(pre + "track_max_m", st.max_err_m)
        .add(pre + "track_rms_m", st.rms_err_m)
        .add(pre + "fov_exits", static_cast<std::int64_t>(st.fov_exits))
        .add(pre + "failures", static_cast<std::int64_t>(st.failures));
  }
  j.print();
  return 0;
}
