// One verdict per flight: each mission kind judged by its own rules on hand-made message streams
// whose outcome is known by construction (straight lines through gates at known positions, a
// reference flown at a known offset, frames missed over a known stretch), and the summary's JSON
// and text with undefined values as null and n/a, never a sentinel number.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <regex>
#include <string>

#include "message_streams.hpp"
#include "pcvpc/evaluation/gate_course.hpp"
#include "pcvpc/evaluation/verdict.hpp"
#include "pcvpc/sim/truth_channel.hpp"
#include "pcvpc/transport/channels.hpp"

namespace pcvpc::evaluation {
namespace {

using model::Quat;
using model::Vec3;

constexpr std::int64_t kT0 = 1000000;  // utime of the first truth sample [us]
constexpr double kSpeed = 2.0;         // along the course [m/s]
constexpr double kDt = 0.01;           // truth period [s]

/// A gate facing a viewer at −x_W (z_L = +x_W, x_L = −y_W, y_L = −z_W).
GateGeometry gateAt(const std::string& name, const Vec3& p_w) {
  GateGeometry g;
  g.name = name;
  g.p_w = p_w;
  g.q_wl = Quat(0.5, -0.5, 0.5, -0.5);
  g.inner_m = 1.5;
  return g;
}

/// Along x_W at kSpeed from (0, y, 3), heading +x_W.
class ConstantSpeedLine : public model::Trajectory {
 public:
  explicit ConstantSpeedLine(double y) : y_(y) {}
  model::TrajectorySample sample(double t) const override {
    model::TrajectorySample r;
    r.p_w = Vec3(kSpeed * std::clamp(t, 0.0, duration()), y_, 3.0);
    r.v_w = Vec3(kSpeed, 0, 0);
    return r;
  }
  double duration() const override { return 10.0; }

 private:
  double y_;
};

/// Two gates on the line y = 0, z = 3 at x = 5 and x = 12, tags `tag_up_m` above their centres;
/// the reference along the line 5 m to the side (tracking far off by design).
EvaluationSpec courseSpec(double tag_up_m) {
  EvaluationSpec spec;
  spec.kind = MissionKind::kGateCourse;
  spec.scenario = "two_gates";
  spec.gates = {gateAt("gate_a", Vec3(5, 0, 3)), gateAt("gate_b", Vec3(12, 0, 3))};
  for (const GateGeometry& g : spec.gates) spec.gate_tags_w.push_back(g.p_w + Vec3(0, 0, tag_up_m));
  spec.trajectory = std::make_shared<ConstantSpeedLine>(5.0);
  return spec;
}

/// Flies `path(t)` (level, heading +x_W) for `duration_s` from the start of the mission clock,
/// frames every 3rd truth sample, detected unless `missed(t)`.
template <class Path, class Missed>
FlightSummary fly(const EvaluationSpec& spec, double duration_s, Path path, Missed missed) {
  FlightEvaluator e(spec);
  feed(e, transport::kReference, referenceAt(kT0));
  const int n = static_cast<int>(std::lround(duration_s / kDt));
  for (int k = 0; k <= n; ++k) {
    const double t = kDt * k;
    const std::int64_t utime = kT0 + std::llround(t * 1e6);
    feed(e, sim::kSimTruth, truthAt(utime, path(t), Vec3(kSpeed, 0, 0)));
    if (k % 3 == 0) feed(e, transport::kTag, tagAt(utime, !missed(t)));
  }
  return e.summary();
}

Vec3 straight(double t) { return Vec3(kSpeed * t, 0, 3); }
bool never(double) { return false; }

/// When the current target, `dz` above the camera on a level pass along x at speed kSpeed, leaves
/// the top of the image before its gate at x_gate: the camera (CameraMount's p_cb_b ahead of and
/// above the body centre) sees it at s_y = −dz / dx, outside once below the image's top edge.
double leavesViewS(const EvaluationSpec& spec, double x_gate, double tag_up_m) {
  const model::CameraMount mount;
  const double dz = 3.0 + tag_up_m - (3.0 + mount.p_cb_b.z());
  const double dx = dz / -spec.image.edge_min.y();
  return (x_gate - mount.p_cb_b.x() - dx) / kSpeed;
}

TEST(Verdict, ACourseThroughEveryGateIsASuccessWhateverTheTrackingAndTheTagStream) {
  const EvaluationSpec spec = courseSpec(0.5);
  // Frames missed for 2 s and the reference 5 m away: a trajectory's rules would fail both.
  const auto missed = [](double t) { return t > 3.0 && t < 5.0; };
  const FlightSummary s = fly(spec, 7.0, straight, missed);
  EXPECT_TRUE(s.success) << s.reason;
  EXPECT_EQ(s.kind, MissionKind::kGateCourse);
  EXPECT_EQ(s.gates, 2);
  EXPECT_EQ(s.gates_inside, 2);
  ASSERT_EQ(s.crossings.size(), 2u);
  // Crossed on the line through both centres: at x = 5 (t = 2.5 s) and x = 12 (t = 6 s).
  EXPECT_NEAR(s.crossings[0].t_s, 2.5, 1e-9);
  EXPECT_NEAR(s.crossings[1].t_s, 6.0, 1e-9);
  EXPECT_NEAR(s.crossings[1].margin_m, 0.75, 1e-9);
  EXPECT_NEAR(s.course_time_s.value_or(NAN), 6.0, 1e-9);
  // Blind only in the last passage: from the tag leaving the top of the image to the crossing
  // (gate_a's tag hands over to gate_b's, in view, as soon as it leaves).
  EXPECT_NEAR(s.blind_s_max.value_or(NAN), 6.0 - leavesViewS(spec, 12.0, 0.5), 2 * kDt);
  EXPECT_NEAR(s.tracking_max_m.value_or(NAN), 5.0, 1e-6);  // reported, not judged
  EXPECT_EQ(verdictLine(s).rfind("two_gates: SUCCESS — 2 of 2 gates crossed inside", 0), 0u)
      << verdictLine(s);

  // The same flight judged as a trajectory fails on exactly what the course does not judge.
  EvaluationSpec as_trajectory = spec;
  as_trajectory.kind = MissionKind::kTrajectory;
  const FlightSummary t = fly(as_trajectory, 7.0, straight, missed);
  EXPECT_FALSE(t.success);
  EXPECT_NE(t.reason.find("tracking error 5 m"), std::string::npos) << t.reason;
  EXPECT_NE(t.reason.find("tag lost"), std::string::npos) << t.reason;
}

TEST(Verdict, ACourseMissingAGateFailsNamingTheGate) {
  const EvaluationSpec spec = courseSpec(0.5);
  // Through gate_a, then veering to y = 1 (0.25 m beyond the 0.75 m half-opening) before gate_b.
  const auto veer = [](double t) {
    const double x = kSpeed * t;
    return Vec3(x, std::clamp((x - 8.0) / 3.0, 0.0, 1.0), 3);
  };
  const FlightSummary wide = fly(spec, 7.0, veer, never);
  EXPECT_FALSE(wide.success);
  EXPECT_EQ(wide.gates_inside, 1);
  // The missed gate comes first; behind gate_b its tag is out of view to the end of the track.
  EXPECT_EQ(wide.reason.find("gate 2 missed (gate_b: crossed 0.25 m outside its opening)"), 0u)
      << wide.reason;
  EXPECT_EQ(verdictLine(wide), "two_gates: FAILED — " + wide.reason);
  EXPECT_FALSE(wide.course_time_s.has_value());

  // Stopped between the gates: gate 2 is never crossed.
  const auto stop = [](double t) { return Vec3(std::min(kSpeed * t, 9.0), 0, 3); };
  const FlightSummary short_of = fly(spec, 7.0, stop, never);
  EXPECT_FALSE(short_of.success);
  EXPECT_EQ(short_of.reason.find("gate 2 missed (gate_b: never crossed)"), 0u) << short_of.reason;
}

TEST(Verdict, ACourseWithTheTargetOutOfViewBeyondTheBoundFailsOnVisibility) {
  // Tags 2.5 m above the openings leave the image early: the last passage is blind for longer
  // than max_blind_s although both gates are crossed inside.
  const EvaluationSpec spec = courseSpec(2.5);
  const double blind = 6.0 - leavesViewS(spec, 12.0, 2.5);
  ASSERT_GT(blind, spec.max_blind_s);  // the geometry does what the test needs
  const FlightSummary s = fly(spec, 7.0, straight, never);
  EXPECT_FALSE(s.success);
  EXPECT_EQ(s.gates_inside, 2);
  EXPECT_NEAR(s.blind_s_max.value_or(NAN), blind, 2 * kDt);
  EXPECT_NE(s.reason.find("current target out of view"), std::string::npos) << s.reason;
  // With the bound above the blind passage, the same flight succeeds.
  EvaluationSpec lenient = spec;
  lenient.max_blind_s = blind + 0.1;
  EXPECT_TRUE(fly(lenient, 7.0, straight, never).success);
}

/// A straight 5 m reference along x, flown `offset_m` beside it.
EvaluationSpec lineSpec(MissionKind kind) {
  EvaluationSpec spec;
  spec.kind = kind;
  spec.scenario = kind == MissionKind::kOrbit ? "orbit" : "line";
  model::WaypointSpec w;
  w.points_w = {Vec3(0, 0, 3), Vec3(5, 0, 3)};
  w.v_max_mps = 2;
  spec.trajectory = std::make_shared<model::WaypointTrajectory>(w);
  return spec;
}

template <class Missed>
FlightSummary flyLine(const EvaluationSpec& spec, double offset_m, Missed missed) {
  return fly(
      spec, 3.0,
      [&](double t) -> Vec3 { return spec.trajectory->sample(t).p_w + Vec3(0, offset_m, 0); },
      missed);
}

TEST(Verdict, ATrajectoryIsJudgedByItsTracking) {
  // A constant lateral offset: RMSE and max error both equal it.
  const FlightSummary close = flyLine(lineSpec(MissionKind::kTrajectory), 1.0, never);
  EXPECT_TRUE(close.success) << close.reason;
  EXPECT_NEAR(close.tracking_rmse_m.value_or(NAN), 1.0, 1e-9);
  EXPECT_EQ(verdictLine(close), "line: SUCCESS — tracking RMSE 1.00 m, max 1.00 m");
  const FlightSummary far = flyLine(lineSpec(MissionKind::kTrajectory), 2.0, never);
  EXPECT_FALSE(far.success);
  EXPECT_EQ(verdictLine(far), "line: FAILED — tracking error 2 m");
}

TEST(Verdict, AnOrbitLosingTheLandmarkFailsOnVisibility) {
  const EvaluationSpec spec = lineSpec(MissionKind::kOrbit);
  const FlightSummary seen = flyLine(spec, 0.0, never);
  EXPECT_TRUE(seen.success) << seen.reason;
  EXPECT_EQ(verdictLine(seen),
            "orbit: SUCCESS — tracking RMSE 0.00 m, max 0.00 m; landmark lost at most 0.00 s");
  // Frames in [1.0, 1.5) s missed: lost from the first missed frame (1.02 s) to the next
  // detection (1.5 s), tracking perfect.
  const FlightSummary lost = flyLine(spec, 0.0, [](double t) { return t >= 1.0 && t < 1.5; });
  EXPECT_FALSE(lost.success);
  EXPECT_NEAR(lost.tag_lost_longest_s.value_or(NAN), 0.48, 1e-6);
  EXPECT_EQ(lost.reason, "landmark lost 0.48 s");
  EXPECT_NEAR(lost.tracking_max_m.value_or(NAN), 0.0, 1e-9);
}

TEST(Verdict, AGateReachIsJudgedByConvergence) {
  EvaluationSpec spec;
  spec.scenario = "reach";
  spec.goal_p_w = Vec3(4, 0, 3);
  // 0 → 4 m at 2 m/s, then hover: converged (slow and within 0.3 m) at t = 2 s.
  const auto path = [](double t) { return Vec3(std::min(kSpeed * t, 4.0), 0, 3); };
  FlightEvaluator e(spec);
  feed(e, transport::kReference, referenceAt(kT0));
  for (int k = 0; k <= 400; ++k) {
    const double t = kDt * k;
    const std::int64_t utime = kT0 + std::llround(t * 1e6);
    feed(e, sim::kSimTruth, truthAt(utime, path(t), Vec3(t < 2.0 ? kSpeed : 0.0, 0, 0)));
    if (k % 3 == 0) feed(e, transport::kTag, tagAt(utime, true));
  }
  const FlightSummary s = e.summary();
  EXPECT_TRUE(s.success) << s.reason;
  EXPECT_NEAR(s.time_to_converge_s.value_or(NAN), 2.0, 1e-9);
  EXPECT_NEAR(s.average_speed_mps.value_or(NAN), 2.0, 1e-9);
  EXPECT_EQ(verdictLine(s),
            "reach: SUCCESS — converged in 2.00 s (final error 0.00 m, average speed 2.00 m/s)");
  EXPECT_FALSE(s.tracking_rmse_m.has_value());  // a gate reach has no reference to track
  EXPECT_EQ(s.gates, 0);
}

TEST(Verdict, UndefinedValuesAreNullInJsonAndNaInText) {
  // A trajectory flight without any MPC_PLAN: no convergence, no plan margin, no solve times.
  const FlightSummary s = flyLine(lineSpec(MissionKind::kTrajectory), 0.5, never);
  ASSERT_TRUE(s.success) << s.reason;
  const std::string json = s.toJson();
  for (const char* key : {"time_to_converge_s", "average_speed_mps", "final_position_error_m",
                          "min_plan_fov_margin", "solve_p50_ms", "solve_max_ms"}) {
    EXPECT_NE(json.find("\"" + std::string(key) + "\": null"), std::string::npos) << key << json;
  }
  EXPECT_NE(json.find("\"kind\": \"trajectory\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"tracking_rmse_m\": 0.5,"), std::string::npos) << json;
  // No number that stands for "undefined": -1, 1e9, ±999999 or a huge clamp.
  const std::regex sentinel(R"(: (-1|-?1e\+?0?9|-?99999\d*(\.\d+)?)[,}])");
  EXPECT_FALSE(std::regex_search(json, sentinel)) << json;
  EXPECT_EQ(text(s.time_to_converge_s), "n/a");
  EXPECT_EQ(text(s.tracking_rmse_m), "0.50");
  EXPECT_NE(summaryText(s).find("plan n/a"), std::string::npos) << summaryText(s);
  EXPECT_EQ(summaryText(s).find("-1"), std::string::npos) << summaryText(s);
}

TEST(Verdict, ALandmarkBehindTheCameraHasNoImageCoordinates) {
  // The sim keeps s_true finite (±1e6) when the landmark is behind the camera; the evaluator
  // takes the bearing's sign and leaves such samples out of the image statistics.
  EvaluationSpec spec = lineSpec(MissionKind::kTrajectory);
  FlightEvaluator e(spec);
  feed(e, transport::kReference, referenceAt(kT0));
  for (int k = 0; k <= 20; ++k) {
    truth_t m = truthAt(kT0 + 10000 * k, Vec3(0, 0, 3), Vec3::Zero());
    if (k >= 10) {  // behind: bearing along −z_c (q_cl a half turn about x_c), s clamped
      m.q_cl[0] = 0.0;
      m.q_cl[1] = 1.0;
      m.s_true[0] = 1e6;
      m.s_true[1] = -1e6;
      m.tag_in_view = false;
    } else {
      m.s_true[0] = 0.1;
    }
    feed(e, sim::kSimTruth, m);
    feed(e, transport::kTag, tagAt(kT0 + 10000 * k, k < 10));
  }
  const FlightSummary s = e.summary();
  EXPECT_TRUE(std::isnan(e.track().back().s_x));
  EXPECT_NEAR(s.mean_abs_s.value_or(NAN), 0.1, 1e-12);
  EXPECT_NEAR(s.max_true_fov_violation.value_or(NAN), 0.0, 1e-12);
  // The margin of the in-front samples, capped at 0 where the tag is out of view: none behind.
  EXPECT_NEAR(s.min_true_fov_margin.value_or(NAN), spec.image.marginToEdge(0.1, 0.0), 1e-12);
  EXPECT_NE(s.reason.find("tag left the image"), std::string::npos) << s.reason;
}

TEST(Verdict, CourseWorldTakesTheGatesOfTheScenarioInOrder) {
  const sim::Scenario s = sim::loadScenario("slalom_3_gates");
  const CourseWorld c = courseWorld(s);
  ASSERT_EQ(c.gates.size(), 3u);
  EXPECT_EQ(c.gates[1].name, "gate_2");
  EXPECT_NEAR((c.gates[1].p_w - Vec3(14.0, 0.0, 3.5)).norm(), 0.0, 1e-12);
  // The tag sits 1.55 m above the opening's centre: −y_L of the upright gate is +z_W.
  EXPECT_NEAR((c.tags_w[1] - Vec3(14.0, 0.0, 5.05)).norm(), 0.0, 1e-5);
}

}  // namespace
}  // namespace pcvpc::evaluation
