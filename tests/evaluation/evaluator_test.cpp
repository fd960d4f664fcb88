// The flight evaluator: where the image ends (against the pinhole camera) and its success
// criteria on hand-made message streams, independent of the flight stack.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "message_streams.hpp"
#include "pcvpc/control_cmd_t.hpp"
#include "pcvpc/evaluation/evaluator.hpp"
#include "pcvpc/model/camera.hpp"
#include "pcvpc/reference_t.hpp"
#include "pcvpc/sim/truth_channel.hpp"
#include "pcvpc/sim_status_t.hpp"
#include "pcvpc/tag_detection_t.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/truth_t.hpp"

namespace pcvpc::evaluation {
namespace {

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

TEST(FlightEvaluator, GateReachConvergenceTimeAndAverageSpeed) {
  EvaluationSpec spec;
  spec.goal_p_w = model::Vec3(4, 0, 3);
  FlightEvaluator e(spec);
  // Hover at x = 0 for 1.5 s until the controller arms (first REFERENCE, mission time 0), then
  // 0→4 m along x at 1 m/s over 4 s, then hover at the goal for 2 s. Timed on the mission clock.
  for (int k = 0; k <= 750; ++k) {
    const double t = 0.01 * k - 1.5;  // mission time
    const double x = std::clamp(t, 0.0, 4.0);
    const std::int64_t utime = 1000000 + 10000 * k;
    if (k == 150) feed(e, transport::kReference, referenceAt(utime));
    feed(e, sim::kSimTruth,
         truthAt(utime, model::Vec3(x, 0, 3), model::Vec3(t >= 0 && t < 4 ? 1.0 : 0.0, 0, 0)));
    if (k % 3 == 0) feed(e, transport::kTag, tagAt(utime, true));
  }
  const auto s = e.summary();
  EXPECT_TRUE(s.success) << s.reason;
  // |v| < 0.3 only once stopped, |p - goal| < 0.3; the speed over the mission, not the hover
  // before it.
  EXPECT_NEAR(s.time_to_converge_s.value_or(NAN), 4.0, 0.02);
  EXPECT_NEAR(s.average_speed_mps.value_or(NAN), 1.0, 0.02);
  EXPECT_EQ(s.frames, s.detections);
}

TEST(FlightEvaluator, TrueFovViolationIsTheLargestExcessOfTheTrueFeatureOverTheBound) {
  // Bounds s ∈ [−0.9, 0.9] × [−0.65, 0.65] (the default OCP's); the true feature visits the
  // inside, then 0.08 below s_min,y, then 0.03 right of s_max,x: the violation is the largest
  // excess.
  EvaluationSpec spec;
  FlightEvaluator e(spec);
  const model::Vec2 s_true[] = {{0.2, -0.1}, {0.1, -0.73}, {0.93, 0.4}, {0.0, 0.0}};
  std::int64_t t = 1000000;
  for (const auto& s : s_true) {
    truth_t m = truthAt(t, model::Vec3(0, 0, 3), model::Vec3::Zero());
    m.s_true[0] = s.x();
    m.s_true[1] = s.y();
    feed(e, sim::kSimTruth, m);
    t += 10000;
  }
  EXPECT_NEAR(e.summary().max_true_fov_violation.value_or(NAN), 0.08, 1e-12);
  EXPECT_NEAR(spec.image.beyondFov(0.93, 0.4), 0.03, 1e-12);
  EXPECT_EQ(spec.image.beyondFov(0.89, -0.49), 0.0);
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
  EXPECT_NEAR(s.tag_lost_longest_s.value_or(NAN), 0.30, 1e-6);
  EXPECT_NE(s.reason.find("tag lost"), std::string::npos) << s.reason;
  EXPECT_NEAR(s.tracking_max_m.value_or(NAN), 0.0, 1e-9);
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
  EXPECT_NEAR(s.tracking_max_m.value_or(NAN), 2.0, 1e-9);
  EXPECT_NE(s.reason.find("tracking error"), std::string::npos) << s.reason;
}

// --- Excused windows (fault campaigns) ----------------------------------------------------------

/// A 3 s straight-line flight on the reference: frames every 30 ms, missed in [1.0, 1.5) s, the
/// vehicle 2 m off the track and at 0.1 m altitude in [1.2, 1.4) s, failsafe commands in
/// [1.0, 1.2) s. The tag loss runs from the first missed frame (1.02 s) to the next detection
/// (1.5 s). Judged with `excused`.
FlightSummary faultyFlight(const std::vector<sim::TimeWindow>& excused,
                           std::int8_t failsafe_mode = control_cmd_t::MODE_FAILSAFE) {
  EvaluationSpec spec;
  spec.kind = EvaluationSpec::Kind::kTrajectory;
  model::WaypointSpec w;
  w.points_w = {model::Vec3(0, 0, 3), model::Vec3(5, 0, 3)};
  w.v_max_mps = 2;
  spec.trajectory = std::make_shared<model::WaypointTrajectory>(w);
  spec.excused = excused;
  FlightEvaluator e(spec);
  feed(e, transport::kReference, referenceAt(1000000));
  for (int k = 0; k <= 300; ++k) {
    const auto t = 1000000 + 10000 * k;
    const auto r = spec.trajectory->sample(0.01 * k);
    const bool off = k >= 120 && k < 140;
    const model::Vec3 p = off ? model::Vec3(r.p_w.x(), 2.0, 0.1) : r.p_w;
    feed(e, sim::kSimTruth, truthAt(t, p, r.v_w));
    if (k % 3 == 0) feed(e, transport::kTag, tagAt(t, !(k >= 100 && k < 150)));
    if (k % 5 == 0) {
      control_cmd_t c{};
      c.utime = t;
      c.thrust = 9.81;
      c.mode = k >= 100 && k < 120 ? failsafe_mode : control_cmd_t::MODE_MPC;
      feed(e, transport::kControl, c);
    }
  }
  return e.summary();
}

TEST(FlightEvaluator, ExcusedWindowForgivesLossDeviationDescentAndFailsafeInsideIt) {
  // The evaluator's clock starts at the first truth sample (t = 0 at utime 1 s).
  const FlightSummary judged = faultyFlight({});
  EXPECT_FALSE(judged.success);
  for (const char* why : {"tag lost", "tracking error", "altitude below", "failsafe"})
    EXPECT_NE(judged.reason.find(why), std::string::npos) << why << ": " << judged.reason;
  EXPECT_NEAR(judged.judged_tag_lost_longest_s.value_or(NAN), 0.48, 1e-6);

  const FlightSummary excused = faultyFlight({{0.95, 1.55}});
  EXPECT_TRUE(excused.success) << excused.reason;
  // What happened is still reported over the whole flight.
  EXPECT_NEAR(excused.tag_lost_longest_s.value_or(NAN), 0.48, 1e-6);
  EXPECT_NEAR(excused.tracking_max_m.value_or(NAN), std::hypot(2.0, 2.9), 1e-6);
  EXPECT_EQ(excused.judged_tag_lost_longest_s, 0.0);
  EXPECT_GT(excused.failsafe_commands, 0);
}

TEST(FlightEvaluator, TheControllersVelocityHoldIsAFailsafeToo) {
  // The stop the controller flies on its own estimate is no more a mission than the autopilot's.
  const FlightSummary judged = faultyFlight({}, control_cmd_t::MODE_VELOCITY_HOLD);
  EXPECT_NE(judged.reason.find("failsafe"), std::string::npos) << judged.reason;
  EXPECT_EQ(judged.failsafe_commands, 4);  // k = 100, 105, 110, 115
  const FlightSummary excused = faultyFlight({{0.95, 1.55}}, control_cmd_t::MODE_VELOCITY_HOLD);
  EXPECT_EQ(excused.reason.find("failsafe"), std::string::npos) << excused.reason;
}

TEST(FlightEvaluator, ExcusedWindowJudgesWhatLiesOutsideIt) {
  // Covers everything but the last 0.25 s of the tag loss [1.02, 1.5): 0.25 s > 0.2 s.
  const FlightSummary tail = faultyFlight({{0.9, 1.25}});
  EXPECT_FALSE(tail.success);
  EXPECT_NEAR(tail.judged_tag_lost_longest_s.value_or(NAN), 0.25, 1e-6);
  EXPECT_NE(tail.reason.find("tag lost"), std::string::npos) << tail.reason;
  // Two windows leaving 0.15 s of the loss in between: shorter than 0.2 s, but the vehicle is off
  // the track in the gap.
  const FlightSummary gap = faultyFlight({{0.9, 1.2}, {1.35, 1.6}});
  EXPECT_NEAR(gap.judged_tag_lost_longest_s.value_or(NAN), 0.15, 1e-6);
  EXPECT_EQ(gap.reason.find("tag lost"), std::string::npos) << gap.reason;
  EXPECT_NE(gap.reason.find("tracking error"), std::string::npos) << gap.reason;
  EXPECT_NE(gap.reason.find("altitude below"), std::string::npos) << gap.reason;
  EXPECT_EQ(gap.reason.find("failsafe"), std::string::npos) << gap.reason;
}

TEST(FlightEvaluator, ExcusedWindowDoesNotForgiveASimFailure) {
  EvaluationSpec spec;
  spec.goal_p_w = model::Vec3(0, 0, 3);
  spec.excused = {{0.0, 100.0}};
  FlightEvaluator e(spec);
  for (int k = 0; k <= 100; ++k) {
    feed(e, sim::kSimTruth,
         truthAt(1000000 + 10000 * k, model::Vec3(0, 0, 3), model::Vec3::Zero()));
    if (k % 3 == 0) feed(e, transport::kTag, tagAt(1000000 + 10000 * k, true));
  }
  sim_status_t st{};
  st.utime = 2000000;
  st.state = sim_status_t::STATE_FAILED;
  st.reason = "tilt 85 deg";
  st.scenario = "x";
  feed(e, transport::kSimStatus, st);
  const auto s = e.summary();
  EXPECT_FALSE(s.success);
  EXPECT_NE(s.reason.find("sim failed"), std::string::npos) << s.reason;
}

TEST(FlightEvaluator, GateReachConvergenceNeitherStartsNorBreaksInsideAnExcusedWindow) {
  // At the goal from the start, but pushed 1 m off it in [2.0, 2.5) s, frames missed there.
  auto fly = [](const std::vector<sim::TimeWindow>& excused, double limit_s) {
    EvaluationSpec spec;
    spec.goal_p_w = model::Vec3(4, 0, 3);
    spec.converge_time_limit_s = limit_s;
    spec.excused = excused;
    FlightEvaluator e(spec);
    for (int k = 0; k <= 500; ++k) {
      const bool pushed = k >= 200 && k < 250;
      feed(e, sim::kSimTruth,
           truthAt(1000000 + 10000 * k, model::Vec3(pushed ? 5 : 4, 0, 3), model::Vec3::Zero()));
      if (k % 3 == 0) feed(e, transport::kTag, tagAt(1000000 + 10000 * k, !pushed));
    }
    return e.summary();
  };
  const FlightSummary plain = fly({}, 15.0);
  EXPECT_FALSE(plain.success);
  EXPECT_NEAR(plain.time_to_converge_s.value_or(NAN), 2.5, 1e-6);  // converged again after the push
  EXPECT_NE(plain.reason.find("tag missed"), std::string::npos) << plain.reason;
  const FlightSummary excused = fly({{1.9, 2.6}}, 15.0);
  EXPECT_TRUE(excused.success) << excused.reason;
  // The push did not break convergence.
  EXPECT_NEAR(excused.time_to_converge_s.value_or(NAN), 0.0, 1e-6);
  // A window at the start: convergence counts from its end.
  const FlightSummary late = fly({{0.0, 3.0}}, 2.9);
  EXPECT_NEAR(late.time_to_converge_s.value_or(NAN), 3.0, 1e-6);
  EXPECT_NE(late.reason.find("not converged"), std::string::npos) << late.reason;
}

}  // namespace
}  // namespace pcvpc::evaluation
