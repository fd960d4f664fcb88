#include "pcvpc/controller/mode_manager.hpp"

namespace pcvpc::controller {

const char* toString(FailsafeCause cause) {
  switch (cause) {
    case FailsafeCause::kNone:
      return "none";
    case FailsafeCause::kStaleEstimate:
      return "stale estimate";
    case FailsafeCause::kImuStale:
      return "IMU stale";
    case FailsafeCause::kVelocityHeadingStale:
      return "velocity and heading stale";
    case FailsafeCause::kFeatureLost:
      return "feature lost";
    case FailsafeCause::kInvalidReference:
      return "invalid reference";
    case FailsafeCause::kSolverFailures:
      return "consecutive solver failures";
    case FailsafeCause::kPlanExhausted:
      return "plan exhausted";
    case FailsafeCause::kExcessiveTilt:
      return "excessive tilt";
  }
  return "unknown";  // unreachable: every enumerator is handled above
}

const char* toString(ControlMode mode) {
  switch (mode) {
    case ControlMode::kIdle:
      return "idle";
    case ControlMode::kActive:
      return "active";
    case ControlMode::kFailsafe:
      return "failsafe";
  }
  return "unknown";  // unreachable
}

const char* toString(FailsafeLaw law) {
  switch (law) {
    case FailsafeLaw::kNone:
      return "none";
    case FailsafeLaw::kVelocityHold:
      return "velocity hold";
    case FailsafeLaw::kAutopilot:
      return "autopilot";
  }
  return "unknown";  // unreachable
}

bool isEstimateCause(FailsafeCause cause) {
  return cause == FailsafeCause::kStaleEstimate || cause == FailsafeCause::kImuStale ||
         cause == FailsafeCause::kVelocityHeadingStale;
}

ModeManager::ModeManager(const FailsafeParams& params, double stale_timeout_s)
    : params_(params), stale_timeout_s_(stale_timeout_s) {}

FailsafeCause ModeManager::causeAt(const ModeInputs& in) {
  if (in.velocity_stale && in.heading_stale) {
    if (!vel_heading_stale_since_) vel_heading_stale_since_ = in.now_utime;
  } else if (in.has_estimate && in.estimate_age_s <= stale_timeout_s_) {
    vel_heading_stale_since_.reset();  // a fresh estimate says at least one of them is back
  }
  estimate_usable_ = false;
  velocity_usable_ = false;
  if (!in.has_estimate) return FailsafeCause::kStaleEstimate;
  if (!(in.estimate_age_s <= stale_timeout_s_)) return FailsafeCause::kStaleEstimate;
  if (in.imu_stale) return FailsafeCause::kImuStale;
  velocity_usable_ = !in.velocity_stale;
  if (vel_heading_stale_since_ &&
      1e-6 * static_cast<double>(in.now_utime - *vel_heading_stale_since_) >
          params_.velocity_heading_stale_s) {
    return FailsafeCause::kVelocityHeadingStale;
  }
  if (!in.feature_valid) return FailsafeCause::kFeatureLost;
  estimate_usable_ = true;
  if (reference_invalid_) return FailsafeCause::kInvalidReference;
  if (consecutive_failures_ >= params_.max_solver_failures) return FailsafeCause::kSolverFailures;
  if (in.plan_exhausted) return FailsafeCause::kPlanExhausted;
  // Hysteresis: once tilted past the bound, level by 10° before flying plans again.
  const bool tilted = mode_ == ControlMode::kFailsafe && cause_ == FailsafeCause::kExcessiveTilt
                          ? in.tilt_deg > params_.max_tilt_deg - 10.0
                          : in.tilt_deg > params_.max_tilt_deg;
  if (tilted) return FailsafeCause::kExcessiveTilt;
  return FailsafeCause::kNone;
}

std::optional<ModeTransition> ModeManager::update(const ModeInputs& in) {
  holding_ = causeAt(in);
  // Outside kActive a plan is trusted only when solved cold after the last unusable estimate.
  if (mode_ != ControlMode::kActive && !estimate_usable_) need_cold_solve_ = true;
  const ControlMode from = mode_;
  switch (mode_) {
    case ControlMode::kIdle:
      if (holding_ == FailsafeCause::kNone && !need_cold_solve_) mode_ = ControlMode::kActive;
      break;
    case ControlMode::kActive:
      if (holding_ != FailsafeCause::kNone) {
        mode_ = ControlMode::kFailsafe;
        cause_ = holding_;
        need_cold_solve_ = true;
        ++entries_;
      }
      break;
    case ControlMode::kFailsafe:
      if (holding_ == FailsafeCause::kNone && !need_cold_solve_ && !in.landing) {
        mode_ = ControlMode::kActive;
        ++exits_;
      }
      break;
  }
  if (mode_ == from) return std::nullopt;
  ModeTransition t;
  t.utime = in.now_utime;
  t.from = from;
  t.to = mode_;
  t.cause =
      mode_ == ControlMode::kActive && from == ControlMode::kIdle ? FailsafeCause::kNone : cause_;
  t.estimate_age_s = in.has_estimate ? in.estimate_age_s : 0.0;
  t.consecutive_failures = consecutive_failures_;
  return t;
}

void ModeManager::reportSolve(const SolveReport& report) {
  reference_invalid_ = !report.reference_valid;
  if (!report.reference_valid) return;  // nothing was solved
  if (!report.succeeded) {
    ++consecutive_failures_;
    return;
  }
  consecutive_failures_ = 0;
  // Only a cold solve on an estimate that is itself usable ends the need for one: a plan solved
  // from a stale estimate, or shifted from the plan flown before the failsafe, is not fresh; a
  // plan over the FOV constraint chases a tag that is leaving the image.
  if (report.cold_start && estimate_usable_ && report.meets_fov) need_cold_solve_ = false;
}

}  // namespace pcvpc::controller
