// ModeManager as PX4 tests its commander: a sequence of timed events (estimates with their
// flags, solves with their outcomes, ticks with no news) and the mode — and failsafe cause —
// expected after each. Time is injected, so every sequence is exact to the microsecond.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "pcvpc/controller/mode_manager.hpp"

namespace pcvpc::controller {
namespace {

using Mode = ControlMode;
using Cause = FailsafeCause;

/// What happens at one instant of a sequence.
enum class Ev {
  kEstimate,              ///< a fresh estimate (age 0), feature valid, flags clear
  kEstimateNoFeature,     ///< a fresh estimate with feature_valid false
  kEstimateImuStale,      ///< … with FLAG_IMU_STALE
  kEstimateVelStale,      ///< … with FLAG_VELOCITY_STALE
  kEstimateHeadStale,     ///< … with FLAG_HEADING_STALE
  kEstimateVelHeadStale,  ///< … with both
  kEstimateTilted65,      ///< a fresh, usable estimate tilted 65° (below max_tilt_deg 70°)
  kEstimateTilted75,      ///< … tilted 75° (above it)
  kSolveOk,               ///< a solve on the last estimate succeeded (cold when the manager asks)
  kSolveOkWarm,           ///< a solve succeeded but was warm-started regardless of the manager
  kSolveOkOffFov,         ///< the iterate is flown, but it breaks the FOV constraint (cold when
                   ///< asked): STATUS_INFEASIBLE with a worse shifted plan, or a penalty plan
  kSolveFail,          ///< the solver failed (the shifted plan is published)
  kSolveBadReference,  ///< the reference was unusable: nothing solved
  kTick,               ///< a CONTROL tick with no news
};

struct Step {
  double t_s;
  Ev ev;
  Mode mode;                   ///< expected after the event
  Cause cause = Cause::kNone;  ///< expected cause() after the event
};

constexpr std::int64_t kT0 = 1'700'000'000'000'000;  // a CLOCK_REALTIME-like origin [us]

/// Plays steps into a ModeManager the way ControllerNode drives it: an update after every
/// estimate, after every solve and at every tick; a solved plan lasts horizon_s.
class Sequence {
 public:
  explicit Sequence(FailsafeParams p = FailsafeParams(), double stale_timeout_s = 0.2)
      : m_(p, stale_timeout_s) {}

  void play(const std::vector<Step>& steps) {
    for (const Step& s : steps) {
      apply(s.t_s, s.ev);
      ASSERT_EQ(toString(m_.mode()), std::string(toString(s.mode))) << "at t = " << s.t_s;
      ASSERT_EQ(toString(m_.cause()), std::string(toString(s.cause))) << "at t = " << s.t_s;
    }
  }
  const ModeManager& manager() const { return m_; }
  /// Solves since the start that were (asked to be) cold.
  int coldSolves() const { return cold_solves_; }

 private:
  static std::int64_t us(double t_s) { return kT0 + std::llround(t_s * 1e6); }

  void apply(double t_s, Ev ev) {
    const std::int64_t now = us(t_s);
    switch (ev) {
      case Ev::kEstimate:
      case Ev::kEstimateNoFeature:
      case Ev::kEstimateImuStale:
      case Ev::kEstimateVelStale:
      case Ev::kEstimateHeadStale:
      case Ev::kEstimateVelHeadStale:
      case Ev::kEstimateTilted65:
      case Ev::kEstimateTilted75:
        has_estimate_ = true;
        tilt_deg_ = ev == Ev::kEstimateTilted65 ? 65.0 : ev == Ev::kEstimateTilted75 ? 75.0 : 0.0;
        estimate_utime_ = now;
        feature_valid_ = ev != Ev::kEstimateNoFeature;
        imu_stale_ = ev == Ev::kEstimateImuStale;
        vel_stale_ = ev == Ev::kEstimateVelStale || ev == Ev::kEstimateVelHeadStale;
        head_stale_ = ev == Ev::kEstimateHeadStale || ev == Ev::kEstimateVelHeadStale;
        break;
      case Ev::kSolveOk:
      case Ev::kSolveOkWarm:
      case Ev::kSolveOkOffFov:
      case Ev::kSolveFail:
      case Ev::kSolveBadReference: {
        SolveReport r;
        r.reference_valid = ev != Ev::kSolveBadReference;
        r.succeeded = ev == Ev::kSolveOk || ev == Ev::kSolveOkWarm || ev == Ev::kSolveOkOffFov;
        r.meets_fov = ev != Ev::kSolveOkOffFov;
        r.cold_start = ev != Ev::kSolveOkWarm && m_.coldStartRequired();
        cold_solves_ += r.cold_start ? 1 : 0;
        m_.reportSolve(r);
        if (r.succeeded) plan_end_utime_ = now + 1000000;  // N dt = 1 s
        break;
      }
      case Ev::kTick:
        break;
    }
    ModeInputs in;
    in.now_utime = now;
    in.has_estimate = has_estimate_;
    in.estimate_age_s = 1e-6 * static_cast<double>(now - estimate_utime_);
    in.imu_stale = imu_stale_;
    in.velocity_stale = vel_stale_;
    in.heading_stale = head_stale_;
    in.feature_valid = feature_valid_;
    in.plan_exhausted = now >= plan_end_utime_;
    in.tilt_deg = tilt_deg_;
    m_.update(in);
  }

  ModeManager m_;
  bool has_estimate_ = false, feature_valid_ = false;
  bool imu_stale_ = false, vel_stale_ = false, head_stale_ = false;
  std::int64_t estimate_utime_ = 0;
  std::int64_t plan_end_utime_ = 0;  // no plan yet
  double tilt_deg_ = 0.0;
  int cold_solves_ = 0;
};

/// Idle → active: the first successful solve on a usable estimate (t = 0 … 0.06).
const std::vector<Step> kTakeOff = {
    {0.00, Ev::kEstimateNoFeature, Mode::kIdle},  // waiting for the landmark
    {0.01, Ev::kEstimate, Mode::kIdle},           // feature, but no plan yet
    {0.02, Ev::kSolveFail, Mode::kIdle},          // a failed first solve flies nothing
    {0.03, Ev::kEstimate, Mode::kIdle},
    {0.04, Ev::kSolveOk, Mode::kActive},  // cold (the first), succeeded
    {0.05, Ev::kEstimate, Mode::kActive},
    {0.06, Ev::kSolveOk, Mode::kActive},
};

std::vector<Step> after(const std::vector<Step>& a, const std::vector<Step>& b) {
  std::vector<Step> out = a;
  out.insert(out.end(), b.begin(), b.end());
  return out;
}

TEST(ModeManager, IdleUntilTheFirstSuccessfulColdSolveAndNeverFailsafeBefore) {
  Sequence s;
  s.play({
      {0.0, Ev::kTick, Mode::kIdle},               // nothing received yet
      {0.1, Ev::kEstimateNoFeature, Mode::kIdle},  // no feature yet: waiting, not a failsafe
      {0.5, Ev::kTick, Mode::kIdle},               // even a stale estimate: nothing to stop
      {0.6, Ev::kEstimateImuStale, Mode::kIdle},
      {0.7, Ev::kEstimate, Mode::kIdle},
      {0.71, Ev::kSolveFail, Mode::kIdle},
      {0.72, Ev::kSolveBadReference, Mode::kIdle},
      {0.73, Ev::kEstimate, Mode::kIdle},
      {0.74, Ev::kSolveOk, Mode::kActive},
  });
  EXPECT_EQ(s.manager().entries(), 0);
  EXPECT_EQ(s.coldSolves(), 3);  // every solve before the first success was cold
  EXPECT_FALSE(s.manager().coldStartRequired());
}

TEST(ModeManager, StaleEstimateEntersAfterTheTimeoutAndAColdSolveOnAFreshOneLeaves) {
  Sequence s;
  s.play(after(kTakeOff, {
                             // Estimator frozen after t = 0.05: ticks at 20 Hz, age judged at now.
                             {0.10, Ev::kTick, Mode::kActive},
                             {0.25, Ev::kTick, Mode::kActive},  // 0.20 s old: not yet
                             {0.2501, Ev::kTick, Mode::kFailsafe, Cause::kStaleEstimate},
                             {1.00, Ev::kTick, Mode::kFailsafe, Cause::kStaleEstimate},
                             // Back: a fresh estimate alone is not enough …
                             {1.01, Ev::kEstimate, Mode::kFailsafe, Cause::kStaleEstimate},
                             // … nor a warm solve shifted from the plan flown before …
                             {1.02, Ev::kSolveOkWarm, Mode::kFailsafe, Cause::kStaleEstimate},
                             // … nor a failed cold one; a successful cold solve is.
                             {1.03, Ev::kEstimate, Mode::kFailsafe, Cause::kStaleEstimate},
                             {1.04, Ev::kSolveFail, Mode::kFailsafe, Cause::kStaleEstimate},
                             {1.05, Ev::kEstimate, Mode::kFailsafe, Cause::kStaleEstimate},
                             {1.06, Ev::kSolveOk, Mode::kActive},
                         }));
  EXPECT_EQ(s.manager().entries(), 1);
  EXPECT_EQ(s.manager().exits(), 1);
  EXPECT_EQ(s.manager().lastCause(), Cause::kStaleEstimate);
}

TEST(ModeManager, ImuStaleEntersAtOnce) {
  Sequence s;
  s.play(after(kTakeOff, {
                             {0.07, Ev::kEstimateImuStale, Mode::kFailsafe, Cause::kImuStale},
                             {0.08, Ev::kSolveOk, Mode::kFailsafe, Cause::kImuStale},
                             // IMU back: the cold solve made while it was stale does not count.
                             {0.09, Ev::kEstimate, Mode::kFailsafe, Cause::kImuStale},
                             {0.10, Ev::kSolveOk, Mode::kActive},
                         }));
  EXPECT_EQ(s.manager().entries(), 1);
}

TEST(ModeManager, VelocityOrHeadingAloneNeverAndBothOnlyAfterTheConfiguredTime) {
  FailsafeParams p;
  p.velocity_heading_stale_s = 0.5;
  Sequence s(p);
  s.play(after(kTakeOff,
               {
                   {0.10, Ev::kEstimateVelStale, Mode::kActive},
                   {0.11, Ev::kSolveOk, Mode::kActive},
                   {1.00, Ev::kEstimateVelStale, Mode::kActive},  // for a second
                   {1.01, Ev::kSolveOk, Mode::kActive},
                   {1.02, Ev::kEstimateHeadStale, Mode::kActive},
                   {1.03, Ev::kSolveOk, Mode::kActive},
                   // Both from t = 1.04: tolerated for 0.5 s.
                   {1.04, Ev::kEstimateVelHeadStale, Mode::kActive},
                   {1.05, Ev::kSolveOk, Mode::kActive},
                   {1.54, Ev::kEstimateVelHeadStale, Mode::kActive},
                   {1.5401, Ev::kTick, Mode::kFailsafe, Cause::kVelocityHeadingStale},
                   // Heading back, velocity still stale: the cause has cleared.
                   {1.60, Ev::kEstimateVelStale, Mode::kFailsafe, Cause::kVelocityHeadingStale},
                   {1.61, Ev::kSolveOk, Mode::kActive},
                   // The timer restarts: both stale again, 0.3 s is fine.
                   {2.00, Ev::kEstimateVelHeadStale, Mode::kActive},
                   {2.01, Ev::kSolveOk, Mode::kActive},
                   {2.30, Ev::kEstimateVelHeadStale, Mode::kActive},
               }));
  EXPECT_EQ(s.manager().entries(), 1);
  EXPECT_EQ(s.manager().exits(), 1);
}

TEST(ModeManager, FeatureLostEntersAndTheLandmarkBackWithAColdSolveLeaves) {
  Sequence s;
  s.play(after(kTakeOff, {
                             {0.07, Ev::kEstimateNoFeature, Mode::kFailsafe, Cause::kFeatureLost},
                             {0.50, Ev::kEstimateNoFeature, Mode::kFailsafe, Cause::kFeatureLost},
                             {0.51, Ev::kEstimate, Mode::kFailsafe, Cause::kFeatureLost},
                             {0.52, Ev::kSolveOk, Mode::kActive},
                         }));
}

TEST(ModeManager, TiltPastTheBoundEntersAndLevelling10DegreesBelowItLeaves) {
  FailsafeParams p;
  p.max_tilt_deg = 70.0;  // off by default (180)
  Sequence s(p);
  s.play(after(kTakeOff,
               {
                   {0.07, Ev::kEstimateTilted65, Mode::kActive},  // steep but below the bound
                   {0.08, Ev::kSolveOk, Mode::kActive},
                   {0.09, Ev::kEstimateTilted75, Mode::kFailsafe, Cause::kExcessiveTilt},
                   {0.10, Ev::kEstimateTilted65, Mode::kFailsafe, Cause::kExcessiveTilt},  // 60°
                   {0.11, Ev::kSolveOk, Mode::kFailsafe, Cause::kExcessiveTilt},  // still tilted
                   {0.12, Ev::kEstimate, Mode::kActive},  // level, after a cold solve
               }));
  EXPECT_EQ(s.manager().entries(), 1);
  Sequence off;  // the default never enters on tilt
  off.play(after(kTakeOff, {{0.07, Ev::kEstimateTilted75, Mode::kActive}}));
}

TEST(ModeManager, KConsecutiveSolverFailuresEnterAndASuccessInBetweenResetsTheCount) {
  FailsafeParams p;
  ASSERT_EQ(p.max_solver_failures, 5);  // the documented default
  Sequence s(p);
  std::vector<Step> steps = kTakeOff;
  double t = 0.1;
  auto fails = [&](int n, Mode mode_after_last, Cause cause_after_last) {
    for (int i = 1; i <= n; ++i) {
      steps.push_back({t, Ev::kEstimate, Mode::kActive});
      const bool last = i == n;
      steps.push_back({t + 0.01, Ev::kSolveFail, last ? mode_after_last : Mode::kActive,
                       last ? cause_after_last : Cause::kNone});
      t += 0.02;
    }
  };
  fails(4, Mode::kActive, Cause::kNone);  // four in a row are tolerated
  steps.push_back({t, Ev::kEstimate, Mode::kActive});
  steps.push_back({t + 0.01, Ev::kSolveOk, Mode::kActive});  // … and a success resets the count
  t += 0.02;
  fails(4, Mode::kActive, Cause::kNone);
  steps.push_back({t, Ev::kEstimate, Mode::kActive});
  steps.push_back({t + 0.01, Ev::kSolveFail, Mode::kFailsafe, Cause::kSolverFailures});  // fifth
  t += 0.02;
  steps.push_back({t, Ev::kEstimate, Mode::kFailsafe, Cause::kSolverFailures});
  steps.push_back({t + 0.01, Ev::kSolveOkWarm, Mode::kFailsafe, Cause::kSolverFailures});
  steps.push_back({t + 0.02, Ev::kEstimate, Mode::kFailsafe, Cause::kSolverFailures});
  steps.push_back({t + 0.03, Ev::kSolveOk, Mode::kActive});  // cold, succeeded
  s.play(steps);
  EXPECT_EQ(s.manager().entries(), 1);
  EXPECT_EQ(s.manager().consecutiveFailures(), 0);
}

TEST(ModeManager, AColdPlanThatBreaksTheFovConstraintDoesNotEndTheFailsafe) {
  // After five failed solves the failsafe levels the vehicle. A cold plan that is flown although
  // it breaks the FOV constraint (the hover warm start breaks it more) must not hand the vehicle
  // back: such plans command the rate bounds towards a tag that is leaving the image, and
  // alternating them with the failsafe flipped a 10 m/s trapezoid trial.
  Sequence s;
  std::vector<Step> steps = kTakeOff;
  double t = 0.1;
  for (int i = 1; i <= 5; ++i) {
    steps.push_back({t, Ev::kEstimate, Mode::kActive});
    steps.push_back({t + 0.01, Ev::kSolveFail, i == 5 ? Mode::kFailsafe : Mode::kActive,
                     i == 5 ? Cause::kSolverFailures : Cause::kNone});
    t += 0.02;
  }
  steps.push_back({t, Ev::kEstimate, Mode::kFailsafe, Cause::kSolverFailures});
  steps.push_back({t + 0.01, Ev::kSolveOkOffFov, Mode::kFailsafe, Cause::kSolverFailures});
  steps.push_back({t + 0.02, Ev::kEstimate, Mode::kFailsafe, Cause::kSolverFailures});
  steps.push_back({t + 0.03, Ev::kSolveOkOffFov, Mode::kFailsafe, Cause::kSolverFailures});
  steps.push_back({t + 0.04, Ev::kEstimate, Mode::kFailsafe, Cause::kSolverFailures});
  steps.push_back({t + 0.05, Ev::kSolveOk, Mode::kActive});  // cold, within the FOV bounds
  s.play(steps);
  EXPECT_EQ(s.manager().entries(), 1);
  EXPECT_EQ(s.manager().exits(), 1);
}

TEST(ModeManager, AnUnusableReferenceEntersAtOnceAndLeavesWithAColdSolveOnAUsableOne) {
  Sequence s;
  s.play(
      after(kTakeOff, {
                          {0.07, Ev::kEstimate, Mode::kActive},
                          {0.08, Ev::kSolveBadReference, Mode::kFailsafe, Cause::kInvalidReference},
                          {0.09, Ev::kEstimate, Mode::kFailsafe, Cause::kInvalidReference},
                          {0.10, Ev::kSolveBadReference, Mode::kFailsafe, Cause::kInvalidReference},
                          {0.11, Ev::kEstimate, Mode::kFailsafe, Cause::kInvalidReference},
                          {0.12, Ev::kSolveOk, Mode::kActive},
                      }));
}

TEST(ModeManager, APlanPlayedToItsEndEnters) {
  // Fresh estimates keep coming but no solve succeeds for longer than the plan lasts (1 s), with
  // fewer failures than K (a slow solve rate).
  Sequence s;
  s.play(after(kTakeOff, {
                             {0.50, Ev::kEstimate, Mode::kActive},
                             {1.00, Ev::kEstimate, Mode::kActive},
                             {1.05, Ev::kSolveFail, Mode::kActive},
                             {1.059, Ev::kEstimate, Mode::kActive},
                             {1.06, Ev::kTick, Mode::kFailsafe, Cause::kPlanExhausted},
                             {1.07, Ev::kEstimate, Mode::kFailsafe, Cause::kPlanExhausted},
                             {1.08, Ev::kSolveOk, Mode::kActive},
                         }));
}

TEST(ModeManager, TheFirstHoldingCauseIsReportedAndEachEpisodeCountsOnce) {
  Sequence s;
  s.play(after(kTakeOff, {
                             // An IMU-stale estimate that then goes stale itself: the entry's
                             // cause is the one kept for the episode.
                             {0.07, Ev::kEstimateImuStale, Mode::kFailsafe, Cause::kImuStale},
                             {0.50, Ev::kTick, Mode::kFailsafe, Cause::kImuStale},  // entry cause
                             {0.51, Ev::kEstimate, Mode::kFailsafe, Cause::kImuStale},
                             {0.52, Ev::kSolveOk, Mode::kActive},
                             {0.53, Ev::kEstimateNoFeature, Mode::kFailsafe, Cause::kFeatureLost},
                         }));
  EXPECT_EQ(s.manager().entries(), 2);
  EXPECT_EQ(s.manager().exits(), 1);
  EXPECT_EQ(s.manager().lastCause(), Cause::kFeatureLost);
}

TEST(ModeManager, AnEstimateLostAgainBeforeTheExitNeedsAnotherColdSolve) {
  Sequence s;
  s.play(after(kTakeOff, {
                             {0.07, Ev::kEstimateImuStale, Mode::kFailsafe, Cause::kImuStale},
                             {0.08, Ev::kEstimate, Mode::kFailsafe, Cause::kImuStale},
                             // A cold success on an estimate without the feature is not trusted.
                             {0.09, Ev::kEstimateNoFeature, Mode::kFailsafe, Cause::kImuStale},
                             {0.10, Ev::kSolveOk, Mode::kFailsafe, Cause::kImuStale},
                             {0.11, Ev::kEstimate, Mode::kFailsafe, Cause::kImuStale},
                             {0.12, Ev::kSolveOk, Mode::kActive},
                         }));
  EXPECT_EQ(s.coldSolves(), 2 + 2);  // take-off's two, then both in the failsafe
}

TEST(ModeManager, ReportsTransitionsWithTheirCause) {
  ModeManager m(FailsafeParams(), 0.2);
  ModeInputs in;
  in.now_utime = kT0;
  in.has_estimate = true;
  in.feature_valid = true;
  in.plan_exhausted = true;
  EXPECT_FALSE(m.update(in).has_value());
  m.reportSolve({true, true, true});
  in.plan_exhausted = false;
  const auto up = m.update(in);
  ASSERT_TRUE(up.has_value());
  EXPECT_EQ(up->from, Mode::kIdle);
  EXPECT_EQ(up->to, Mode::kActive);
  EXPECT_EQ(up->cause, Cause::kNone);
  in.now_utime += 300000;
  in.estimate_age_s = 0.3;
  const auto down = m.update(in);
  ASSERT_TRUE(down.has_value());
  EXPECT_EQ(down->to, Mode::kFailsafe);
  EXPECT_EQ(down->cause, Cause::kStaleEstimate);
  EXPECT_DOUBLE_EQ(down->estimate_age_s, 0.3);
  EXPECT_EQ(down->utime, kT0 + 300000);
  EXPECT_FALSE(m.update(in).has_value());  // no change, no transition
  EXPECT_TRUE(m.coldStartRequired());
}

/// A ModeManager flying plans at kT0 (first cold solve succeeded on a usable estimate).
ModeManager activeManager(ModeInputs* in) {
  ModeManager m(FailsafeParams(), 0.2);
  in->now_utime = kT0;
  in->has_estimate = true;
  in->feature_valid = true;
  m.update(*in);
  m.reportSolve({true, true, true});
  m.update(*in);
  return m;
}

TEST(ModeManager, TheVelocityHoldFliesWhileTheEstimateIsFreshTheAutopilotWhenItFailed) {
  ModeInputs in;
  ModeManager m = activeManager(&in);
  ASSERT_EQ(m.mode(), Mode::kActive);
  EXPECT_EQ(m.law(), FailsafeLaw::kNone);
  const auto at = [&](double t_s) { in.now_utime = kT0 + std::llround(t_s * 1e6); };
  // Causes 4–8 on a fresh estimate: the controller flies it.
  at(0.01);
  in.feature_valid = false;
  m.update(in);
  EXPECT_EQ(m.cause(), Cause::kFeatureLost);
  EXPECT_EQ(m.law(), FailsafeLaw::kVelocityHold);
  // The estimate failing within the failsafe: the autopilot; recovering: the hold again.
  at(0.02);
  in.imu_stale = true;
  m.update(in);
  EXPECT_EQ(m.law(), FailsafeLaw::kAutopilot);
  EXPECT_EQ(m.holdingCause(), Cause::kImuStale);
  in.imu_stale = false;
  in.velocity_stale = true;  // velocity alone stale: no cause, but nothing to brake on
  m.update(in);
  EXPECT_EQ(m.law(), FailsafeLaw::kAutopilot);
  EXPECT_EQ(m.holdingCause(), Cause::kFeatureLost);
  in.velocity_stale = false;
  m.update(in);
  EXPECT_EQ(m.law(), FailsafeLaw::kVelocityHold);
  in.estimate_age_s = 0.21;
  m.update(in);
  EXPECT_EQ(m.law(), FailsafeLaw::kAutopilot);
  EXPECT_EQ(m.entries(), 1);
  // Entered on the estimate itself: the autopilot from the start.
  ModeInputs in2;
  ModeManager m2 = activeManager(&in2);
  in2.now_utime += 10000;
  in2.imu_stale = true;
  m2.update(in2);
  EXPECT_EQ(m2.cause(), Cause::kImuStale);
  EXPECT_EQ(m2.law(), FailsafeLaw::kAutopilot);
  for (const Cause c : {Cause::kStaleEstimate, Cause::kImuStale, Cause::kVelocityHeadingStale}) {
    EXPECT_TRUE(isEstimateCause(c)) << toString(c);
  }
  for (const Cause c : {Cause::kFeatureLost, Cause::kInvalidReference, Cause::kSolverFailures,
                        Cause::kPlanExhausted, Cause::kExcessiveTilt}) {
    EXPECT_FALSE(isEstimateCause(c)) << toString(c);
  }
}

TEST(ModeManager, AFailsafeEndsBeforeTheDescentButNotOnceTheVehicleLands) {
  for (const bool landing : {false, true}) {
    ModeInputs in;
    ModeManager m = activeManager(&in);
    in.now_utime += 10000;
    in.feature_valid = false;
    m.update(in);
    ASSERT_EQ(m.mode(), Mode::kFailsafe);
    in.landing = landing;  // the velocity hold's descent has (not) begun
    in.now_utime += 10000;
    in.feature_valid = true;
    m.update(in);
    m.reportSolve({true, true, true});  // cold, on a usable estimate
    const auto t = m.update(in);
    EXPECT_EQ(m.holdingCause(), Cause::kNone);
    if (landing) {
      EXPECT_FALSE(t.has_value());
      EXPECT_EQ(m.mode(), Mode::kFailsafe);
      EXPECT_EQ(m.exits(), 0);
      EXPECT_EQ(m.law(), FailsafeLaw::kVelocityHold);
    } else {
      ASSERT_TRUE(t.has_value());
      EXPECT_EQ(m.mode(), Mode::kActive);
      EXPECT_EQ(m.exits(), 1);
    }
  }
}

}  // namespace
}  // namespace pcvpc::controller
