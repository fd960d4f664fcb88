// The landmark lost for good at the fastest point of every mission type (lockstep flights): the
// controller, whose estimate stays fresh on IMU, velocity and heading, flies its velocity hold —
// brake, hover, descend, land. Judged on the true state (runner::StopMonitor): the horizontal
// distance from the entry to the touchdown point within the braking bound v²/(2 · 3 m/s²) + 1 m
// (v the true horizontal speed at entry), a touchdown at ≤ 0.3 m/s horizontal and ≤ 0.8 m/s
// vertical, the tilt below 60°, and no altitude under 0.3 m before the landing descent.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "pcvpc/evaluation/evaluator.hpp"
#include "pcvpc/experiments/fastest_points.hpp"
#include "pcvpc/runner/trial.hpp"

namespace pcvpc::experiments {
namespace {

constexpr double kMaxTouchdownHorizontalMps = 0.3;
constexpr double kMaxTouchdownVerticalMps = 0.8;
constexpr double kMaxTiltDeg = 60.0;
constexpr double kMinAltitudeBeforeLandingM = 0.3;

class FeatureLostForGood : public ::testing::TestWithParam<int> {};

TEST_P(FeatureLostForGood, AtTheFastestPointTheVehicleBrakesAndLandsWithinTheBrakingBound) {
  const ExperimentOptions opt;
  const std::vector<FastestPointCase> cases = fastestPointCases(opt, 0);
  const FastestPointCase& fc = cases.at(static_cast<std::size_t>(GetParam()));
  runner::TrialConfig c = fc.trial;
  const double armed_s = runner::missionStartS(c, sim::Scenario::kArmingS + 1.0);
  ASSERT_GE(armed_s, 0.0) << fc.name << ": never armed";
  // Hidden feature_lost_age_s before the fastest point: the estimator declares the landmark lost,
  // and the stop begins, where the vehicle is fastest.
  const double t0 = armed_s + fc.fastest_mission_s - c.stack.estimator.feature_lost_age_s;
  sim::Occlusion hidden;
  hidden.t0_s = t0;
  hidden.t1_s = 1e9;  // for good
  hidden.mode = "tag";
  c.mission.scenario.faults.occlusions.push_back(hidden);

  // PCVPC_STOP_LOG_DIR=DIR keeps each flight's LCM log (DIR/<case>.lcmlog) for pcvpc_logdump.
  if (const char* dir = std::getenv("PCVPC_STOP_LOG_DIR")) {
    c.log_path = std::string(dir) + "/" + fc.name + ".lcmlog";
  }
  const runner::TrialOutcome o = runner::runTrial(c);
  // One stop, never resumed (the landmark stays hidden), ending the flight.
  ASSERT_EQ(o.stops.size(), 1u) << fc.name << ": failsafes after the landmark was hidden";
  ASSERT_NE(o.finalStop(), nullptr) << fc.name << ": the mission resumed";
  const runner::StopRecord& s = *o.finalStop();
  std::printf(
      "%s: hidden at %.2f s (reference %.2f m/s); %s at %.2f s, %.2f m/s true; drift %.2f m "
      "(bound %.2f m); touchdown %.2f s later at %.3f m/s horizontal, %.3f m/s vertical; max tilt "
      "%.1f deg; lowest %.2f m before the landing at %.2f s; sim '%s'\n",
      fc.name.c_str(), t0, fc.fastest_speed_mps, s.entry_by.c_str(), s.entry_s, s.entry_speed_mps,
      s.drift_m, s.brakingBoundM(), s.touchdown_s - s.entry_s, s.touchdown_horizontal_mps,
      s.touchdown_vertical_mps, s.max_tilt_after_entry_deg, s.min_altitude_before_landing_m,
      s.landing_phase_s, o.summary.sim_reason.c_str());

  EXPECT_NE(o.summary.sim_state, "failed") << o.summary.sim_reason;
  // The estimate outlives the feature: the controller flies the stop, not the autopilot.
  EXPECT_EQ(s.entry_by, "velocity hold");
  // The estimator declares the landmark lost feature_lost_age_s after the last fused image; the
  // controller's next estimate enters the stop.
  EXPECT_GE(s.entry_s, t0);
  EXPECT_LT(s.entry_s, t0 + c.stack.estimator.feature_lost_age_s + 0.2)
      << "the loss was declared late";
  if (fc.fastest_speed_mps > 0.0) {
    // The stop begins at speed: the vehicle flew on the propagated feature until the loss.
    EXPECT_GT(s.entry_speed_mps, 0.6 * fc.fastest_speed_mps);
  }
  ASSERT_TRUE(s.touched_down) << fc.name << ": no touchdown";
  EXPECT_LE(s.drift_m, s.brakingBoundM());
  EXPECT_LE(s.touchdown_horizontal_mps, kMaxTouchdownHorizontalMps);
  EXPECT_LE(s.touchdown_vertical_mps, kMaxTouchdownVerticalMps);
  // From the loss on (the blind flight before the loss is declared, then the stop).
  EXPECT_LT(s.max_tilt_after_entry_deg, kMaxTiltDeg);
  EXPECT_LT(evaluation::maxTiltFromDeg(*o.evaluator, t0), kMaxTiltDeg);
  EXPECT_TRUE(s.descent_announced);
  EXPECT_GE(s.min_altitude_before_landing_m, kMinAltitudeBeforeLandingM);
  // The simulator's own record of the contact agrees with the truth stream's.
  ASSERT_TRUE(o.touchdown.has_value());
  EXPECT_NEAR(o.touchdown->speed_mps, s.touchdown_vertical_mps, 0.05);
}

std::string caseName(const ::testing::TestParamInfo<int>& info) {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const FastestPointCase& c : fastestPointCases(ExperimentOptions(), 0)) n.push_back(c.name);
    return n;
  }();
  return names.at(static_cast<std::size_t>(info.param));
}

INSTANTIATE_TEST_SUITE_P(EveryMissionType, FeatureLostForGood, ::testing::Range(0, 5), caseName);

}  // namespace
}  // namespace pcvpc::experiments
