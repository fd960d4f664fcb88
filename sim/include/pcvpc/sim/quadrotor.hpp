#pragma once
/// @file
/// Quadrotor plant of the simulator: 6-DoF rigid body with position (truth only), X-frame mixer
/// with saturation, per-rotor first-order thrust lag, rotor and body drag, the PX4-like body-rate
/// PID, and ground contact. Frames (DESIGN §2): W z up, B x forward / y left / z up, thrust +z_B.
///
/// Rotor layout (PX4 "quad x" order), d = arm / √2, positions in B and spin (seen from above):
///   0: front right (+d, -d) CCW   1: rear left (-d, +d) CCW
///   2: front left  (+d, +d) CW    3: rear right (-d, -d) CW
/// A CCW rotor's reaction torque on the body is -k_m T about +z_B, a CW rotor's +k_m T.

#include <Eigen/Core>
#include <array>

#include "pcvpc/model/quaternion.hpp"
#include "pcvpc/sim/sim_params.hpp"

namespace pcvpc::sim {

using Vec4 = Eigen::Vector4d;
using Mat3 = Eigen::Matrix3d;

/// Full plant state. Invariant: |q_wb| = 1 after every step.
struct VehicleState {
  Vec3 p_w = Vec3::Zero();       ///< position of B in W [m]
  Vec3 v_w = Vec3::Zero();       ///< velocity of B in W [m/s]
  Quat q_wb = Quat::Identity();  ///< attitude B -> W
  Vec3 omega_b = Vec3::Zero();   ///< body rate in B [rad/s]
  Vec4 thrust_n = Vec4::Zero();  ///< actual rotor thrusts [N]
  bool on_ground = false;        ///< resting on the ground (contact holds it)
};

/// X-frame allocation and saturating mixer.
class Mixer {
 public:
  Mixer(const VehicleParams& vehicle, const MotorParams& motors);

  /// Wrench of rotor thrusts: (collective thrust [N], torque about x_B, y_B, z_B [N m]).
  Vec4 wrench(const Vec4& thrusts_n) const;
  /// Rotor positions in B [m].
  const std::array<Vec3, 4>& rotorPositions() const { return pos_; }
  /// Spin sign per rotor: +1 CCW (reaction torque -k_m T), -1 CW.
  const std::array<double, 4>& spin() const { return spin_; }

  /// Rotor thrust commands for a collective thrust [N] and torque [N m], within
  /// [min_thrust_n, max_thrust_n]. Priorities when saturated (attitude authority before thrust):
  ///   1. roll/pitch torque: kept exactly if it fits the motor range, else scaled down uniformly
  ///      (direction kept);
  ///   2. collective thrust: shifted (up or down) as little as possible to make room for 1;
  ///   3. yaw torque: scaled down until it fits.
  /// `saturated` (optional) is set when any demand was not met.
  Vec4 mix(double thrust_n, const Vec3& torque_nm, bool* saturated = nullptr) const;

 private:
  double t_min_, t_max_;
  std::array<Vec3, 4> pos_;
  std::array<double, 4> spin_;
  Eigen::Matrix4d alloc_, alloc_inv_;
};

/// Body-rate PID (RateControlParams). Output: body torque [N m].
class RateController {
 public:
  RateController(const RateControlParams& params, const Vec3& inertia_kg_m2);
  /// One update with time step dt [s]: setpoint and measured body rates [rad/s].
  Vec3 update(const Vec3& omega_sp, const Vec3& omega, double dt);
  void reset();
  const Vec3& integral() const { return i_term_; }

 private:
  RateControlParams p_;
  Vec3 inertia_;
  Vec3 i_term_ = Vec3::Zero();  // I contribution to α [rad/s^2]
  Vec3 prev_omega_ = Vec3::Zero();
  Vec3 domega_f_ = Vec3::Zero();  // low-passed dω/dt [rad/s^2]
  bool first_ = true;
};

/// Rigid-body + rotor dynamics integrated with RK4 (motor thrusts are part of the RK4 state).
class QuadrotorDynamics {
 public:
  static constexpr int kNx = 17;  ///< p(3) v(3) q(4: w x y z) ω(3) T(4)
  using StateVec = Eigen::Matrix<double, kNx, 1>;

  QuadrotorDynamics(const VehicleParams& vehicle, const MotorParams& motors);

  const Mixer& mixer() const { return mixer_; }
  const VehicleParams& vehicle() const { return vp_; }
  const MotorParams& motors() const { return mp_; }

  static StateVec pack(const VehicleState& s);
  static void unpack(const StateVec& x, VehicleState* s);

  /// ẋ for rotor thrust commands `motor_cmd_n` (held) and wind `wind_w` [m/s] (drag acts on the
  /// air-relative velocity).
  StateVec derivative(const StateVec& x, const Vec4& motor_cmd_n, const Vec3& wind_w) const;
  /// One RK4 step of dt [s], then |q| renormalised. Ground contact is not applied here.
  void step(VehicleState* s, const Vec4& motor_cmd_n, double dt, const Vec3& wind_w) const;
  /// Acceleration of B in W [m/s^2] of the current state (zero when resting on the ground).
  Vec3 acceleration(const VehicleState& s, const Vec4& motor_cmd_n, const Vec3& wind_w) const;

  /// Result of the ground-contact check after a step.
  enum class Contact { kAirborne, kResting, kTouchdown, kCrash };
  /// Applies ground contact: below the clearance height, a touchdown slower than
  /// max_touchdown_speed_mps and less tilted than max_touchdown_tilt_deg comes to rest (p_z held,
  /// v = ω = 0, attitude levelled keeping yaw); a faster or more tilted one is a crash (reported,
  /// the state is still clamped). `impact_speed` gets the downward speed at touchdown [m/s].
  Contact applyGroundContact(VehicleState* s, double* impact_speed = nullptr) const;

  /// Total mechanical energy ½ m |v|² + ½ ωᵀ J ω + m g z [J].
  double energy(const VehicleState& s) const;
  /// Angular momentum in W, R_wb J ω [N m s].
  Vec3 angularMomentumW(const VehicleState& s) const;

 private:
  VehicleParams vp_;
  MotorParams mp_;
  Mixer mixer_;
  Vec3 inertia_;
};

}  // namespace pcvpc::sim
