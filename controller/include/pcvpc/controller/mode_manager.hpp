#pragma once
/// @file
/// When the controller flies its plan and when it hands the vehicle to the autopilot's failsafe
/// (DESIGN §10 "Who owns the last resort"): the autopilot levels, holds zero vertical speed and
/// lands on its own attitude estimate; this state machine only decides *when*, and says so with
/// MODE_FAILSAFE. It never flies anything itself.
///
/// Plain inputs, injected time: every call carries `now` and the quantities measured against it
/// (the estimate's age), no clock is read here, so the same sequence of calls always gives the
/// same modes (tests/controller/mode_manager_test.cpp plays such sequences).
///
///   kIdle ──first successful solve, no cause──▶ kActive ──any cause──▶ kFailsafe
///                                                  ▲                      │
///                                                  └──causes cleared and a successful
///                                                     cold solve after the entry
///
/// Causes, checked in this order (the first that holds is the one reported):
///  1. kStaleEstimate: the newest accepted estimate is older than stale_timeout_s at now;
///  2. kImuStale: the estimator flags its IMU stale (attitude no longer propagated);
///  3. kVelocityHeadingStale: velocity and heading both flagged stale for longer than
///     velocity_heading_stale_s (one of them alone keeps attitude and velocity observable);
///  4. kFeatureLost: the estimator declared the landmark lost (no feature, nothing to solve);
///  5. kInvalidReference: the last reference was non-finite or at/behind the camera plane;
///  6. kSolverFailures: max_solver_failures consecutive solves fell back to the shifted plan;
///  7. kPlanExhausted: now is past the end of the last successfully solved plan;
///  8. kExcessiveTilt: the estimate's tilt is above max_tilt_deg (a plan chasing a reference the
///     thrust cannot follow); it clears 10° below the bound.
/// Leaving failsafe needs every cause cleared — a fresh estimate with clear flags and a valid
/// feature — and a successful cold solve (from hover, not shifted from the stale plan) made
/// after the entry on such an estimate. While coldStartRequired() the caller must cold-start.
///
/// Before the first successful solve the controller is kIdle (MODE_IDLE: the autopilot holds
/// hover); kIdle never enters failsafe — there is no plan yet to stop flying.

#include <cstdint>
#include <optional>

#include "pcvpc/controller/controller_params.hpp"

namespace pcvpc::controller {

enum class ControlMode {
  kIdle,      ///< no plan flown yet: MODE_IDLE
  kActive,    ///< flying the plan: MODE_MPC / MODE_PLAN_HOLD
  kFailsafe,  ///< MODE_FAILSAFE: the autopilot levels, holds vertical speed, lands
};

enum class FailsafeCause {
  kNone,
  kStaleEstimate,
  kImuStale,
  kVelocityHeadingStale,
  kFeatureLost,
  kInvalidReference,
  kSolverFailures,
  kPlanExhausted,
  kExcessiveTilt,
};

/// Short lower-case name ("stale estimate", ...).
const char* toString(FailsafeCause cause);
const char* toString(ControlMode mode);

/// What the controller knows at now_utime.
struct ModeInputs {
  std::int64_t now_utime = 0;   ///< [us]
  bool has_estimate = false;    ///< an estimate has been accepted
  double estimate_age_s = 0.0;  ///< now − the newest accepted estimate's time [s]
  bool imu_stale = false;       ///< that estimate's FLAG_IMU_STALE
  bool velocity_stale = false;  ///< FLAG_VELOCITY_STALE
  bool heading_stale = false;   ///< FLAG_HEADING_STALE
  bool feature_valid = false;   ///< its feature_valid
  double tilt_deg = 0.0;        ///< its tilt: the thrust axis' angle from vertical [deg]
  bool plan_exhausted = false;  ///< now is past the end of the last successfully solved plan
};

/// One solve's outcome, as the caller saw it.
struct SolveReport {
  bool reference_valid = true;  ///< the reference was finite and in front of the camera
  bool succeeded = false;       ///< the solver's iterate was used (not the shifted fallback)
  bool cold_start = false;      ///< started from hover, not from the shifted previous plan
  /// The plan meets the hard FOV constraint (not an iterate published over it, nor a penalty
  /// plan): only such a cold plan ends a failsafe or the wait before the first plan.
  bool meets_fov = true;
};

/// A change of mode, for the caller's log line and counters.
struct ModeTransition {
  std::int64_t utime = 0;  ///< [us]
  ControlMode from = ControlMode::kIdle;
  ControlMode to = ControlMode::kIdle;
  FailsafeCause cause = FailsafeCause::kNone;  ///< entering: why; leaving: the entry's cause
  double estimate_age_s = 0.0;                 ///< at the transition [s]
  int consecutive_failures = 0;
};

class ModeManager {
 public:
  /// `stale_timeout_s`: ControllerParams::stale_timeout_s [s].
  ModeManager(const FailsafeParams& params, double stale_timeout_s);

  /// Re-evaluates the mode at in.now_utime; returns the transition when the mode changed.
  std::optional<ModeTransition> update(const ModeInputs& in);
  /// Records a solve (made on the estimate of the last update()).
  void reportSolve(const SolveReport& report);

  ControlMode mode() const { return mode_; }
  /// The current failsafe's cause; kNone outside failsafe.
  FailsafeCause cause() const {
    return mode_ == ControlMode::kFailsafe ? cause_ : FailsafeCause::kNone;
  }
  /// The cause of the current failsafe, else of the last one (kNone if never).
  FailsafeCause lastCause() const { return cause_; }
  /// The cause that holds now (after the last update), whatever the mode.
  FailsafeCause holdingCause() const { return holding_; }
  /// The next solve must start from hover (before the first success and in failsafe until a cold
  /// solve succeeded).
  bool coldStartRequired() const { return need_cold_solve_; }
  std::int64_t entries() const { return entries_; }
  std::int64_t exits() const { return exits_; }
  int consecutiveFailures() const { return consecutive_failures_; }

 private:
  FailsafeCause causeAt(const ModeInputs& in);

  FailsafeParams params_;
  double stale_timeout_s_;
  ControlMode mode_ = ControlMode::kIdle;
  FailsafeCause cause_ = FailsafeCause::kNone;
  FailsafeCause holding_ = FailsafeCause::kNone;
  bool estimate_usable_ = false;  // the last update's estimate: fresh, flags clear, feature valid
  bool need_cold_solve_ = true;
  bool reference_invalid_ = false;
  int consecutive_failures_ = 0;
  std::optional<std::int64_t> vel_heading_stale_since_;  // now at which both were first stale
  std::int64_t entries_ = 0;
  std::int64_t exits_ = 0;
};

}  // namespace pcvpc::controller
