// Closed loop of the ControllerNode on the model itself (no noise, ideal feature from geometry),
// DESIGN §7 scenarios: gate reaching from the five Table I starts, with and without the perception
// objective, and the quarter circle at 8 m/s. Position is integrated by the test harness only.
// The feature must stay within the FOV bound the controller flies (OcpParams s_min/s_max, eq. (7)):
// here the controller's model is the plant, so nothing but sampling between the shooting nodes
// can carry the true feature past the bound the plan respects.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>

#include "model_loop.hpp"
#include "pcvpc/transport/hygiene.hpp"

namespace pcvpc::controller {
namespace {

using bench::flyOnModel;
using bench::LoopOptions;
using bench::LoopResult;
using bench::LoopSample;
using bench::SolveSample;

struct TableIStart {
  double y_m;
  double heading_deg;
};
constexpr TableIStart kStarts[5] = {{6, -30}, {3, -15}, {0, 0}, {-3, 15}, {-6, 30}};

// The landmark of the paper's gate; the controller itself only sees landmark-relative geometry.
const Vec3 kLandmark(6.0, 0.0, 3.0);
// A trajectory mission's path is relative to the landmark: flown with the landmark at the origin.
const Vec3 kLandmarkAtOrigin = Vec3::Zero();

// Goal point of gate reaching: the real camera centre d* in front of the landmark along +x_W
// (s* = 0 in the world-aligned virtual camera) with the body level at yaw 0.
Vec3 gateGoal(const ControllerParams& p) {
  return kLandmark - Vec3(p.mission.d_star_m, 0.0, 0.0) - p.camera_mount.p_cb_b;
}

LoopResult flyGate(const ControllerParams& p, const TableIStart& s, double duration_s) {
  ControllerNode node(p);
  LoopOptions o;
  o.duration_s = duration_s;
  return flyOnModel(node, Vec3(-2.0, s.y_m, 3.0), s.heading_deg * M_PI / 180.0, kLandmark, o);
}

// The FOV rows hold at the shooting nodes only (dt_s apart, to SolverParams::fov_tolerance); the
// flown feature between the nodes, and while a re-plan shifts them, may pass the bound by a little
// (≤ 0.002 measured on these flights). 0.02 [-] allows that, not a wider bound.
constexpr double kFovSlackOnModel = 0.02;

/// Whether every sample's real-camera image coordinates lie within the FOV bound of `ocp`
/// widened by `slack` on both axes; on failure names the worst sample, its value and the bound.
::testing::AssertionResult staysWithinFlownFov(const LoopResult& r, const OcpParams& ocp,
                                               double slack) {
  double worst = -1e9;
  const LoopSample* at = nullptr;
  for (const auto& s : r.samples) {
    const double excess =
        std::max((s.s_c - ocp.s_max).maxCoeff(), (ocp.s_min - s.s_c).maxCoeff()) - slack;
    if (excess > worst) {
      worst = excess;
      at = &s;
    }
  }
  if (at == nullptr) return ::testing::AssertionFailure() << "no samples";
  if (worst <= 0.0) return ::testing::AssertionSuccess();
  std::ostringstream o;
  o << "feature at s = (" << at->s_c.x() << ", " << at->s_c.y() << ") at t " << at->t_s << " s is "
    << worst << " beyond the flown bound [" << ocp.s_min.transpose() << "] .. ["
    << ocp.s_max.transpose() << "] + " << slack;
  return ::testing::AssertionFailure() << o.str();
}

/// Largest distance to the reference and speed over a trajectory flight.
struct TrackingStats {
  double max_err_m = 0, max_speed_mps = 0;
  bool always_in_front = true;  ///< the landmark never behind the camera
};
TrackingStats trackingStats(const LoopResult& r, const model::Trajectory& traj) {
  TrackingStats t;
  for (const auto& s : r.samples) {
    t.always_in_front = t.always_in_front && s.in_front;
    t.max_err_m = std::max(t.max_err_m, (s.p_w - traj.sample(s.t_s).p_w).norm());
    t.max_speed_mps = std::max(t.max_speed_mps, s.v_w.norm());
  }
  return t;
}

double meanImageNorm(const LoopResult& r) {
  double sum = 0;
  for (const auto& s : r.samples) sum += s.s_c.norm();
  return sum / static_cast<double>(r.samples.size());
}

class GateReaching : public ::testing::TestWithParam<int> {};

TEST_P(GateReaching, ConvergesFromTableIStartAndPerceptionKeepsTagCloserToCentre) {
  const TableIStart start = kStarts[GetParam()];
  ControllerParams with;
  ControllerParams without;
  without.ocp.perception_objective = false;
  // Converged well within the 15 s of DESIGN §7: fly 10 s and judge the end.
  const LoopResult a = flyGate(with, start, 10.0);
  const LoopResult b = flyGate(without, start, 10.0);
  const Vec3 goal = gateGoal(with);
  for (const auto& [r, p] : {std::pair{&a, &with}, std::pair{&b, &without}}) {
    const auto& end = r->samples.back();
    EXPECT_LT((end.p_w - goal).norm(), 0.3) << "final position " << end.p_w.transpose();
    EXPECT_LT(end.v_w.norm(), 0.3);
    EXPECT_EQ(r->failures, 0);
    for (const auto& s : r->samples) {
      ASSERT_TRUE(s.in_front);
      ASSERT_NE(s.mode, int{control_cmd_t::MODE_FAILSAFE}) << "t " << s.t_s;
      ASSERT_NE(s.mode, int{control_cmd_t::MODE_VELOCITY_HOLD}) << "t " << s.t_s;
    }
    EXPECT_TRUE(staysWithinFlownFov(*r, p->ocp, kFovSlackOnModel))
        << (p->ocp.perception_objective ? "with" : "without") << " perception objective";
  }
  // The vehicle really flew there (not a degenerate start).
  EXPECT_GT((a.samples.front().p_w - goal).norm(), 5.0);
  EXPECT_LT(meanImageNorm(a), meanImageNorm(b)) << "perception objective did not help";
}

INSTANTIATE_TEST_SUITE_P(TableI, GateReaching, ::testing::Range(0, 5));

TEST(ClosedLoop, QuarterCircleAt8mpsStaysInFovAndTracks) {
  ControllerParams p;
  p.mission.type = "trajectory";
  p.mission.trajectory = "arc";  // the default arc: the paper's quarter circle
  p.mission.speed_mps = 8.0;
  p.mission.passes = 1;
  ControllerNode node(p);
  const model::Trajectory& traj = *node.mpc().referenceGenerator().trajectory();
  const auto s0 = traj.sample(0.0);
  LoopOptions o;
  o.duration_s = traj.duration() + 0.5;
  const LoopResult r = flyOnModel(node, s0.p_w, s0.yaw, kLandmarkAtOrigin, o);
  const TrackingStats t = trackingStats(r, traj);
  ASSERT_TRUE(t.always_in_front);
  const double max_err = t.max_err_m, max_speed = t.max_speed_mps;
  EXPECT_TRUE(staysWithinFlownFov(r, p.ocp, kFovSlackOnModel));
  EXPECT_EQ(r.failures, 0);
  EXPECT_LT(max_err, 0.5);    // DESIGN §7 failure threshold is 1.5 m
  EXPECT_GT(max_speed, 7.5);  // it did fly the 8 m/s profile
  const auto& end = r.samples.back();
  EXPECT_LT((end.p_w - traj.sample(traj.duration()).p_w).norm(), 0.3);
}

TEST(ClosedLoop, RealTimeIterationFliesTheQuarterCircleAt8mpsInFovAndTracks) {
  // solver.algorithm rti: one Gauss–Newton QP per estimate, prepared after the previous plan was
  // published; the same bounds as the SLSQP flight above.
  ControllerParams p;
  p.solver.algorithm = "rti";
  p.mission.type = "trajectory";
  p.mission.trajectory = "arc";
  p.mission.speed_mps = 8.0;
  p.mission.passes = 1;
  p.max_solve_rate_hz = 100.0;  // a solve per estimate, so each preparation is used
  ControllerNode node(p);
  const model::Trajectory& traj = *node.mpc().referenceGenerator().trajectory();
  const auto s0 = traj.sample(0.0);
  LoopOptions o;
  o.duration_s = traj.duration() + 0.5;
  long ahead = 0, plans = 0;
  std::int64_t last = -1;
  const LoopResult r = flyOnModel(node, s0.p_w, s0.yaw, kLandmarkAtOrigin, o, [&](double) {
    const Plan& plan = node.mpc().plan();
    if (plan.estimate_utime == last) return;
    last = plan.estimate_utime;
    ++plans;
    ahead += plan.prepared_ahead ? 1 : 0;
  });
  const TrackingStats t = trackingStats(r, traj);
  ASSERT_TRUE(t.always_in_front);
  const double max_err = t.max_err_m, max_speed = t.max_speed_mps;
  EXPECT_TRUE(staysWithinFlownFov(r, p.ocp, kFovSlackOnModel));
  EXPECT_EQ(r.failures, 0);
  EXPECT_LT(max_err, 0.5);
  EXPECT_GT(max_speed, 7.5);
  EXPECT_LT((r.samples.back().p_w - traj.sample(traj.duration()).p_w).norm(), 0.3);
  EXPECT_GT(ahead, plans * 9 / 10) << "plans prepared ahead " << ahead << " of " << plans;
  // MPC_PLAN carries each solve's preparation, NODE_HEALTH their count and the longest one.
  long published_ahead = 0;
  double longest = 0.0;
  for (const SolveSample& s : r.solves) {
    if (!s.prepared_ahead) continue;
    ++published_ahead;
    EXPECT_GT(s.prepare_ms, 0.0);
    EXPECT_LT(s.prepare_ms, 1e3);
    longest = std::max(longest, s.prepare_ms);
    EXPECT_EQ(s.penalty_plans, 0);
    EXPECT_EQ(s.shifted_plans, 0);
  }
  EXPECT_GE(published_ahead, ahead - 1);  // the last plan may not be published yet
  const node_health_t h = node.health(1, 0);
  EXPECT_GE(h.preparations, published_ahead);
  EXPECT_LE(h.preparations - h.discarded_preparations, plans);
  EXPECT_GE(h.prepare_ms_max, longest);
  EXPECT_GT(h.prepare_ms_last, 0.0);
  EXPECT_TRUE(transport::allFinite(h));
}

class AlternativeAlgorithm : public ::testing::TestWithParam<const char*> {};

TEST_P(AlternativeAlgorithm, FliesTheQuarterCircleInsideTheFov) {
  // The other NLopt algorithms behind the OcpSolver interface fly the same mission.
  ControllerParams p;
  p.solver.algorithm = GetParam();
  p.mission.type = "trajectory";
  p.mission.speed_mps = 6.0;
  ControllerNode node(p);
  const model::Trajectory& traj = *node.mpc().referenceGenerator().trajectory();
  const auto s0 = traj.sample(0.0);
  LoopOptions o;
  o.duration_s = traj.duration();
  const LoopResult r = flyOnModel(node, s0.p_w, s0.yaw, kLandmarkAtOrigin, o);
  for (const auto& s : r.samples) {
    ASSERT_TRUE(s.in_front);
    EXPECT_LT((s.p_w - traj.sample(s.t_s).p_w).norm(), 0.5) << "t " << s.t_s;
  }
  EXPECT_TRUE(staysWithinFlownFov(r, p.ocp, kFovSlackOnModel)) << GetParam();
  EXPECT_LE(r.failures, 2) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(Nlopt, AlternativeAlgorithm,
                         ::testing::Values("ccsaq", "auglag_slsqp", "auglag_lbfgs"));

TEST(ClosedLoop, WarmStartNeedsFewerEvaluationsThanColdStart) {
  // The same closed-loop sequence of estimates solved warm (shifted previous plan) and cold (hover
  // every time): the cold controller only observes, the warm one flies.
  ControllerParams p;
  ControllerNode node(p);
  LoopOptions o;
  o.duration_s = 2.0;
  const LoopResult flight =
      flyOnModel(node, Vec3(-2.0, 3.0, 3.0), -15.0 * M_PI / 180.0, kLandmark, o);
  ASSERT_GT(flight.samples.size(), 50u);
  // Replay a subset of the flown states through two fresh controllers.
  MpcController warm(p), cold(p);
  cold.setAlwaysColdStart(true);
  long warm_evals = 0, cold_evals = 0;
  int n = 0;
  for (std::size_t i = 0; i < flight.samples.size(); i += 4) {
    const auto& s = flight.samples[i];
    const State x = bench::stateFromGeometry(s.p_w, s.v_w, s.q_wb, kLandmark, p.camera_mount);
    const auto utime = static_cast<std::int64_t>(1000000 + std::llround(s.t_s * 1e6));
    warm_evals += warm.solve(x, Vec3::Zero(), utime, s.t_s).evaluations;
    cold_evals += cold.solve(x, Vec3::Zero(), utime, s.t_s).evaluations;
    ++n;
  }
  EXPECT_LT(warm_evals * 2, cold_evals)
      << "warm " << warm_evals << " cold " << cold_evals << " over " << n << " solves";
}

}  // namespace
}  // namespace pcvpc::controller
