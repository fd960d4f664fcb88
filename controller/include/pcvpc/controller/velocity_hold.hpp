#pragma once
/// @file
/// The controller's failsafe law (DESIGN §11 "Braking before levelling"): a velocity hold on the
/// estimate's v_w and q_wb that brakes the horizontal velocity to zero, holds altitude by vertical
/// velocity, hovers, descends and lands. Plain C++ with injected time (PX4 lib/rate_control
/// style): ControllerNode engages it when ModeManager says the controller flies the failsafe
/// (FailsafeLaw::kVelocityHold) and feeds it every accepted estimate.
///
/// The law, for a velocity set-point v*_w (zero, or (0, 0, −descent_mps) while descending):
///
///   a_h = −k (v_h − v*_h), |a_h| ≤ brake_decel_m_s2            (horizontal, saturated)
///   f_z = g + k_z (v*_z − v_z), clamped to [c_min, c_max']       (vertical first)
///   |f_h| ≤ min(f_z tan θ_max, √(c_max'² − f_z²)), f_h = a_h     (tilt, then thrust bound)
///   c = |f_w|, f_w = a_w − g_w = (f_h, f_z)                      (collective, c ∈ [c_min, c_max'])
///   q_d: z_B along f_w / |f_w|, heading ψ held at the entry's
///   ω_b = K ⊙ 2 vec(q_wb⁻¹ ⊗ q_d) (sign-safe), clamped to ±ocp.omega_max_rad_s
///
/// with c_min = ocp.thrust_min_m_s2, c_max' = OcpParams::collectiveMax(), θ_max =
/// brake_max_tilt_deg. The horizontal part gives way first, so the altitude loop keeps its thrust.
///
/// Phases (control_cmd_t::PHASE_*), advanced by update() on the estimate's velocity:
///   kBrake   ─ |v_h| ≤ stop_speed_mps, or v₀/a + 5/k after the entry at v₀ ─▶ kHover
///   kHover   ─ hover_s later ─▶ kDescend (the mission no longer resumes: landingCommitted())
///   kDescend ─ touchdown seen ─▶ kLanded: thrust c_min, zero rates (rotors idle)
/// Touchdown detector (PX4 land-detector style, on the estimate alone — the controller has no
/// IMU): once the descent has been commanded for the vertical loop's settling time 3 / k_z, in
/// the air v_z ≈ −descent_mps; a vertical speed above −0.3 descent_mps held for landed_time_s
/// while descent is commanded means the ground carries the vehicle.

#include <cstdint>

#include "pcvpc/controller/controller_params.hpp"
#include "pcvpc/model/pcvpc_model.hpp"

namespace pcvpc::controller {

/// The velocity hold's phase; values equal control_cmd_t::PHASE_*.
enum class HoldPhase : std::int8_t {
  kNone = 0,     ///< not engaged
  kBrake = 1,    ///< horizontal velocity to zero, v_z* = 0
  kHover = 2,    ///< zero velocity for hover_s
  kDescend = 3,  ///< v_z* = −descent_mps
  kLanded = 4,   ///< touchdown seen: rotors idle
};

const char* toString(HoldPhase phase);

/// One evaluation of the law.
struct HoldSetpoint {
  Vec3 a_w = Vec3::Zero();  ///< commanded acceleration after the bounds, f_w + g_w [m/s²]
  Vec3 f_w = Vec3::Zero();  ///< mass-normalised thrust vector [m/s²]
  model::Quat q_d = model::Quat::Identity();  ///< desired attitude (thrust axis, held heading)
  model::Input u = model::Input::Zero();      ///< (c [m/s²], ω_b [rad/s])
};

class VelocityHold {
 public:
  /// `params`: gains, bounds and phase timing; `bounds`: thrust and body-rate limits (the OCP's,
  /// which the autopilot accepts). `gravity` [m/s²].
  VelocityHold(const FailsafeParams& params, const OcpParams& bounds,
               double gravity = model::kGravity);

  /// The law alone, for the velocity set-point v_sp_w [m/s] and heading yaw_rad [rad], on the
  /// estimate (v_w [m/s], q_wb). Finite for finite inputs.
  HoldSetpoint law(const Vec3& v_sp_w, double yaw_rad, const Vec3& v_w,
                   const model::Quat& q_wb) const;

  /// Starts braking at now_utime [us] from the estimate (v_w, q_wb): holds its heading; the
  /// command is the law on it (phases advance from the next update()).
  void engage(std::int64_t now_utime, const Vec3& v_w, const model::Quat& q_wb);
  /// Back to kNone (the mission resumed).
  void disengage();
  /// Advances the phase at now_utime on the estimate and returns the command (c, ω_b); a
  /// non-finite estimate keeps the phase and the previous command.
  const model::Input& update(std::int64_t now_utime, const Vec3& v_w, const model::Quat& q_wb);

  bool engaged() const { return phase_ != HoldPhase::kNone; }
  HoldPhase phase() const { return phase_; }
  /// The descent has begun: the vehicle lands, the mission does not resume.
  bool landingCommitted() const {
    return phase_ == HoldPhase::kDescend || phase_ == HoldPhase::kLanded;
  }
  /// The last command (c [m/s²], ω_b [rad/s]); level hover before the first engagement.
  const model::Input& command() const { return u_; }
  /// The velocity set-point of the current phase [m/s].
  Vec3 velocitySetpoint() const;
  /// Horizontal speed at the entry [m/s].
  double entrySpeed() const { return entry_speed_mps_; }
  /// The heading held [rad].
  double heldYaw() const { return yaw_rad_; }
  /// The horizontal deceleration the bounds allow at vertical thrust g:
  /// min(brake_decel_m_s2, g tan θ_max, √(c_max'² − g²)) [m/s²].
  double brakeDecel() const;
  /// When the current phase began [us].
  std::int64_t phaseStartUtime() const { return phase_start_utime_; }

 private:
  void enter(HoldPhase phase, std::int64_t now_utime);

  FailsafeParams p_;
  double thrust_min_, thrust_max_;
  Vec3 omega_max_;
  double g_;
  HoldPhase phase_ = HoldPhase::kNone;
  std::int64_t phase_start_utime_ = 0;
  std::int64_t engage_utime_ = 0;
  double entry_speed_mps_ = 0.0;
  double yaw_rad_ = 0.0;
  bool touchdown_candidate_ = false;        // the vertical speed says "on the ground" ...
  std::int64_t touchdown_since_utime_ = 0;  // ... since then [us]
  model::Input u_;
};

}  // namespace pcvpc::controller
