// Lockstep runner: determinism, latency modelling, and the evaluator's success criteria. The
// flights here (whole stack: simulator, camera, AprilTag, estimator, controller) also check that
// the true feature stays near the FOV bound the controller flies.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>

#include "pcvpc/controller/controller_node.hpp"
#include "pcvpc/estimator/estimator_node.hpp"
#include "pcvpc/model/camera.hpp"
#include "pcvpc/perception/perception_node.hpp"
#include "pcvpc/runner/evaluator.hpp"
#include "pcvpc/runner/log_io.hpp"
#include "pcvpc/runner/trial.hpp"
#include "pcvpc/sim/simulator.hpp"
#include "pcvpc/sim/truth_channel.hpp"
#include "pcvpc/transport/channels.hpp"

namespace pcvpc::runner {
namespace {

// How far the true feature (SIM_TRUTH s_true) may pass the controller's FOV bound [-]. The plan
// keeps the bound at its nodes, but the controller's model has no rate-loop lag, so the real pitch
// overshoots the planned one when a gate reach starts. Measured on gate reach 3 (seeds 7, 8; 1 ms
// controller latency): s_y −0.656 … −0.663 against the bound −0.5, i.e. 0.157–0.163 past it, so
// 0.2 holds the stack to what it flies today; 0.1, which the fastest-arc work is to reach, does
// not hold yet. Broken builds pass it: flying |s_y| ≤ 0.65 internally 0.235, no FOV rows 1.06.
constexpr double kTrueFeatureSlack = 0.2;
// With 40 ms controller latency (10× the default) the overshoot is 0.268 (s_y −0.768); flying
// |s_y| ≤ 0.65 internally it is 0.368.
constexpr double kTrueFeatureSlackSlowController = 0.3;

/// Whether the true feature of every SIM_TRUTH sample the evaluator saw lies within the flown FOV
/// bound (the evaluator's ImageBounds fov_min/fov_max: the OCP's s_min/s_max) widened by `slack`;
/// on failure names the worst sample, its value and the bound.
::testing::AssertionResult trueFeatureStaysNearFlownFov(const FlightEvaluator& e, double slack) {
  const ImageBounds& b = e.spec().image;
  double worst = -1e9;
  const TrackPoint* at = nullptr;
  for (const auto& p : e.track()) {
    const model::Vec2 s(p.s_x, p.s_y);
    const double excess = std::max((s - b.fov_max).maxCoeff(), (b.fov_min - s).maxCoeff()) - slack;
    if (excess > worst) {
      worst = excess;
      at = &p;
    }
  }
  if (at == nullptr) return ::testing::AssertionFailure() << "no truth samples";
  if (worst <= 0.0) return ::testing::AssertionSuccess();
  std::ostringstream o;
  o << "true feature at s = (" << at->s_x << ", " << at->s_y << ") at t " << at->t_s << " s is "
    << worst << " beyond the flown bound [" << b.fov_min.transpose() << "] .. ["
    << b.fov_max.transpose() << "] + " << slack;
  return ::testing::AssertionFailure() << o.str();
}

/// A short gate-reaching flight: its CONTROL payloads in order, and its outcome.
struct ShortFlight {
  std::vector<std::vector<std::uint8_t>> control;
  TrialOutcome outcome;
};

ShortFlight shortGateReach(std::uint64_t seed, double seconds) {
  TrialConfig tc;
  tc.mission = makeMission("gate_reach_3", 0, 1);
  tc.mission.scenario.duration_s = seconds;
  tc.seed = seed;
  const std::string log = ::testing::TempDir() + "det_" + std::to_string(seed) + "_" +
                          std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
                          ".lcmlog";
  tc.log_path = log;
  ShortFlight f;
  f.outcome = runTrial(tc);
  readLog(log, [&](const std::string& ch, std::int64_t, const void* d, int n) {
    if (ch == transport::kControl) {
      const auto* p = static_cast<const std::uint8_t*>(d);
      f.control.emplace_back(p, p + n);
    }
  });
  std::filesystem::remove(log);
  return f;
}

TEST(Lockstep, SameSeedGivesAnIdenticalControlStream) {
  const ShortFlight a = shortGateReach(7, 2.0);
  const ShortFlight b = shortGateReach(7, 2.0);
  ASSERT_GT(a.control.size(), 20u);  // 20 Hz playback over (at least) the first second
  EXPECT_EQ(a.control, b.control);
  const ShortFlight c = shortGateReach(8, 2.0);  // other sensor noise → other commands
  EXPECT_NE(a.control, c.control);
  for (const ShortFlight* f : {&a, &c}) {
    EXPECT_TRUE(trueFeatureStaysNearFlownFov(*f->outcome.evaluator, kTrueFeatureSlack));
  }
}

TEST(Lockstep, ControllerLatencyDelaysItsInputs) {
  // With a large modelled controller latency the first command from a plan is published later.
  auto first_mpc_command = [](std::int64_t controller_us, double fov_slack) {
    TrialConfig tc;
    tc.mission = makeMission("gate_reach_3", 0, 1);
    tc.mission.scenario.duration_s = 1.0;
    tc.stack.lockstep.latency.controller_us = controller_us;
    auto sim = std::make_unique<sim::Simulator>(tc.stack.sim, tc.mission.scenario, 1'000'000);
    std::vector<std::unique_ptr<transport::Node>> nodes;
    nodes.push_back(std::make_unique<perception::PerceptionNode>(tc.stack.perception));
    nodes.push_back(std::make_unique<estimator::EstimatorNode>(tc.stack.estimator));
    controller::ControllerParams cp = tc.stack.controller;
    cp.mission = tc.mission.mission;
    nodes.push_back(std::make_unique<controller::ControllerNode>(withModelledLatency(cp)));
    LockstepRunner runner(std::move(sim), std::move(nodes), tc.stack.lockstep);
    EvaluationSpec spec = tc.mission.eval;
    spec.image = ImageBounds::of(tc.stack.sim.camera, cp.ocp);  // the bound this controller flies
    FlightEvaluator evaluator(spec);
    std::int64_t first_plan = -1;
    runner.setObserver([&](const std::string& ch, std::int64_t t, const void* data, int size) {
      evaluator.observe(ch, t, data, size);
      if (ch == transport::kMpcPlan && first_plan < 0) first_plan = t;
    });
    runner.run(2'100'000);
    return std::make_pair(first_plan, trueFeatureStaysNearFlownFov(evaluator, fov_slack));
  };
  const auto [fast, fast_fov] = first_mpc_command(1000, kTrueFeatureSlack);
  const auto [slow, slow_fov] = first_mpc_command(40000, kTrueFeatureSlackSlowController);
  ASSERT_GT(fast, 0);
  ASSERT_GT(slow, 0);
  EXPECT_GE(slow - fast, 39000 - 1000);  // the plan is 39 ms later (±1 ms scheduler step)
  // Delayed inputs still keep the tag where the controller put it.
  EXPECT_TRUE(fast_fov) << "controller latency 1 ms";
  EXPECT_TRUE(slow_fov) << "controller latency 40 ms";
}

TEST(ImageBounds, EdgesAreWherePinholeCameraSaysTheImageEndsAndFovIsTheOcps) {
  // An asymmetric camera; PinholeCamera::inImage is the oracle for the edges.
  model::CameraIntrinsics k;
  k.width_px = 800;
  k.height_px = 600;
  k.fx_px = 400.0;
  k.fy_px = 380.0;
  k.cx_px = 410.0;
  k.cy_px = 290.0;
  controller::OcpParams ocp;
  ocp.s_min = model::Vec2(-0.7, -0.4);
  ocp.s_max = model::Vec2(0.8, 0.45);
  const ImageBounds b = ImageBounds::of(k, ocp);
  const model::PinholeCamera cam(k);
  const double eps = 1e-9;
  for (int axis = 0; axis < 2; ++axis) {
    for (const double edge : {b.edge_min[axis], b.edge_max[axis]}) {
      const double inward = edge == b.edge_min[axis] ? 1.0 : -1.0;
      model::Vec2 inside = model::Vec2::Zero(), outside = model::Vec2::Zero();
      inside[axis] = edge + inward * eps;
      outside[axis] = edge - inward * 1e-6;
      EXPECT_TRUE(cam.inImage(cam.normalisedToPixel(inside))) << "axis " << axis << " at " << edge;
      EXPECT_FALSE(cam.inImage(cam.normalisedToPixel(outside)))
          << "axis " << axis << " at " << edge;
    }
  }
  EXPECT_EQ(b.fov_min, ocp.s_min);
  EXPECT_EQ(b.fov_max, ocp.s_max);
  // The margin is the distance to the nearest edge, negative outside.
  EXPECT_NEAR(b.marginToEdge(0.0, 0.0),
              std::min({-b.edge_min.x(), b.edge_max.x(), -b.edge_min.y(), b.edge_max.y()}), 1e-12);
  EXPECT_NEAR(b.marginToEdge(b.edge_max.x() - 0.1, 0.0), 0.1, 1e-12);
  EXPECT_NEAR(b.marginToEdge(0.0, b.edge_min.y() - 0.2), -0.2, 1e-12);
}

// --- Evaluator on hand-made streams (independent of the flight stack) ---------------------------

template <class Msg>
void feed(FlightEvaluator& e, const std::string& ch, const Msg& m) {
  std::vector<std::uint8_t> b(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  e.observe(ch, m.utime, b.data(), static_cast<int>(b.size()));
}

truth_t truthAt(std::int64_t utime, const model::Vec3& p, const model::Vec3& v) {
  truth_t t{};
  t.utime = utime;
  for (int i = 0; i < 3; ++i) {
    t.p_w[i] = p[i];
    t.v_w[i] = v[i];
  }
  t.q_wb[0] = 1;
  t.landmark_q_wl[0] = 1;
  t.q_cl[0] = 1;
  t.d_true = 2;
  t.tag_in_view = true;
  return t;
}

tag_detection_t tagAt(std::int64_t utime, bool detected) {
  tag_detection_t m{};
  m.utime = utime;
  m.detected = detected;
  m.bearing[2] = 1;
  m.q_cl[0] = 1;
  m.q_ct[0] = 1;
  m.distance = 2;
  m.reason = detected ? "" : "no_tag";
  return m;
}

/// A REFERENCE whose node 0 is at utime, mission time 0 (a one-interval horizon, the smallest
/// plausible one).
reference_t referenceAt(std::int64_t utime) {
  reference_t m{};
  m.utime = utime;
  m.num_nodes = 2;
  m.dt = 0.05;
  m.mission_time_s = 0;
  m.s_star.assign(2, std::vector<double>(2, 0.0));
  m.d_star.assign(2, 2.0);
  m.v_star.assign(2, std::vector<double>(3, 0.0));
  m.q_star.assign(2, std::vector<double>{1, 0, 0, 0});
  return m;
}

TEST(FlightEvaluator, GateReachConvergenceTimeAndAverageSpeed) {
  EvaluationSpec spec;
  spec.goal_p_w = model::Vec3(4, 0, 3);
  FlightEvaluator e(spec);
  // 0→4 m along x at 1 m/s over 4 s, then hover at the goal for 2 s.
  for (int k = 0; k <= 600; ++k) {
    const double t = 0.01 * k;
    const double x = std::min(t, 4.0);
    feed(e, sim::kSimTruth,
         truthAt(1000000 + 10000 * k, model::Vec3(x, 0, 3), model::Vec3(t < 4 ? 1.0 : 0.0, 0, 0)));
    if (k % 3 == 0) feed(e, transport::kTag, tagAt(1000000 + 10000 * k, true));
  }
  const auto s = e.summary();
  EXPECT_TRUE(s.success) << s.reason;
  EXPECT_NEAR(s.time_to_converge_s, 4.0, 0.02);  // |v| < 0.3 only once stopped, |p - goal| < 0.3
  EXPECT_NEAR(s.average_speed_mps, 1.0, 0.02);
  EXPECT_EQ(s.frames, s.detections);
}

TEST(FlightEvaluator, TrajectoryFailsOnTagLossLongerThanLimit) {
  EvaluationSpec spec;
  spec.kind = EvaluationSpec::Kind::kTrajectory;
  model::WaypointSpec w;
  w.points_w = {model::Vec3(0, 0, 3), model::Vec3(5, 0, 3)};
  w.v_max_mps = 2;
  spec.trajectory = std::make_shared<model::WaypointTrajectory>(w);
  FlightEvaluator e(spec);
  feed(e, transport::kReference, referenceAt(1000000));
  for (int k = 0; k <= 300; ++k) {
    const auto t = 1000000 + 10000 * k;
    const auto r = spec.trajectory->sample(0.01 * k);
    feed(e, sim::kSimTruth, truthAt(t, r.p_w, r.v_w));
    // Frames every 30 ms; frames in [1.0, 1.3) s are missed: a 0.3 s loss.
    if (k % 3 == 0) feed(e, transport::kTag, tagAt(t, !(k >= 100 && k < 130)));
  }
  const auto s = e.summary();
  EXPECT_FALSE(s.success);
  EXPECT_NEAR(s.tag_lost_longest_s, 0.30, 1e-6);
  EXPECT_NE(s.reason.find("tag lost"), std::string::npos) << s.reason;
  EXPECT_NEAR(s.tracking_max_m, 0.0, 1e-9);
}

TEST(FlightEvaluator, TrajectoryFailsOnTrackingError) {
  EvaluationSpec spec;
  spec.kind = EvaluationSpec::Kind::kTrajectory;
  model::WaypointSpec w;
  w.points_w = {model::Vec3(0, 0, 3), model::Vec3(5, 0, 3)};
  spec.trajectory = std::make_shared<model::WaypointTrajectory>(w);
  FlightEvaluator e(spec);
  feed(e, transport::kReference, referenceAt(1000000));
  for (int k = 0; k <= 100; ++k) {
    const auto r = spec.trajectory->sample(0.01 * k);
    feed(e, sim::kSimTruth, truthAt(1000000 + 10000 * k, r.p_w + model::Vec3(0, 2.0, 0), r.v_w));
    if (k % 3 == 0) feed(e, transport::kTag, tagAt(1000000 + 10000 * k, true));
  }
  const auto s = e.summary();
  EXPECT_FALSE(s.success);
  EXPECT_NEAR(s.tracking_max_m, 2.0, 1e-9);
  EXPECT_NE(s.reason.find("tracking error"), std::string::npos) << s.reason;
}

}  // namespace
}  // namespace pcvpc::runner
