#pragma once
/// @file
/// When the controller flies its plan, when it declares a failsafe, and who flies the failsafe
/// (DESIGN §11 "Braking before levelling": the last resort is layered by what is still alive).
/// While the estimate's attitude and velocity are fresh, the controller flies it itself with its
/// velocity hold (velocity_hold.hpp; MODE_VELOCITY_HOLD: brake, hover, descend, land); when the
/// estimate itself has failed it says MODE_FAILSAFE and the autopilot's last resort flies. This
/// state machine decides *when* and *whose*; the law is elsewhere.
///
/// Plain inputs, injected time: every call carries `now` and the quantities measured against it
/// (the estimate's age), no clock is read here, so the same sequence of calls always gives the
/// same modes (tests/controller/mode_manager_test.cpp plays such sequences).
///
///   kIdle ──first successful solve, no cause──▶ kActive ──any cause──▶ kFailsafe
///                                                  ▲                      │
///                                                  └──causes cleared and a successful
///                                                     cold solve after the entry, and the
///                                                     velocity hold's descent not begun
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
/// Who flies a failsafe (law()), at every update: the velocity hold while the estimate is fresh
/// (age ≤ stale_timeout_s), its IMU not stale and its velocity not flagged stale — so for causes
/// 4–8 —, else the autopilot (MODE_FAILSAFE; always for causes 1–3). The law may change within a
/// failsafe as the estimate fails and recovers.
/// Leaving failsafe needs every cause cleared — a fresh estimate with clear flags and a valid
/// feature —, a successful cold solve (from hover, not shifted from the stale plan) made after
/// the entry on such an estimate, and the velocity hold not yet descending (ModeInputs::landing:
/// once the descent has begun the vehicle lands). While coldStartRequired() the caller must
/// cold-start.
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
  kFailsafe,  ///< a failsafe: flown as law() says
};

/// Who flies the failsafe.
enum class FailsafeLaw {
  kNone,          ///< no failsafe
  kVelocityHold,  ///< the controller, MODE_VELOCITY_HOLD on its fresh estimate
  kAutopilot,     ///< MODE_FAILSAFE: the estimate itself failed, the autopilot's last resort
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
const char* toString(FailsafeLaw law);
/// The estimate itself failed (causes 1–3): no controller law can fly on it.
bool isEstimateCause(FailsafeCause cause);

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
  bool landing = false;  ///< the velocity hold's descent has begun: the failsafe no longer ends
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
  /// Who flies the failsafe at the last update (kNone outside failsafe).
  FailsafeLaw law() const {
    if (mode_ != ControlMode::kFailsafe) return FailsafeLaw::kNone;
    return velocity_usable_ ? FailsafeLaw::kVelocityHold : FailsafeLaw::kAutopilot;
  }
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
  bool velocity_usable_ = false;  // ... fresh, IMU and velocity not stale: the velocity hold flies
  bool need_cold_solve_ = true;
  bool reference_invalid_ = false;
  int consecutive_failures_ = 0;
  std::optional<std::int64_t> vel_heading_stale_since_;  // now at which both were first stale
  std::int64_t entries_ = 0;
  std::int64_t exits_ = 0;
};

}  // namespace pcvpc::controller
