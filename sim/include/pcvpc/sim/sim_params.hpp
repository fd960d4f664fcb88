#pragma once
/// @file
/// Simulator parameters (DESIGN §6), one struct per component, defaults in-class (3DR-Iris-like),
/// YAML keys equal to the field names (config/sim.yaml lists every key):
///
///   physics_hz, vehicle, motors, rate_control, command, sensors, camera, camera_mount, render

#include "pcvpc/model/camera.hpp"
#include "pcvpc/model/quaternion.hpp"
#include "pcvpc/sim/renderer.hpp"

namespace pcvpc::params {
class ParamReader;
}

namespace pcvpc::sim {

/// Rigid body, drag and ground contact.
struct VehicleParams {
  double mass_kg = 1.5;                     ///< [kg]
  Vec3 inertia_kg_m2{0.035, 0.046, 0.098};  ///< principal inertia diag(Jxx, Jyy, Jzz) [kg m^2]
  double arm_length_m = 0.25;               ///< centre to rotor, X frame at ±45° [m]
  double gravity_mps2 = 9.81;               ///< |g|, g_w = (0, 0, -g) [m/s^2]
  Vec3 body_drag_n_s_m{0.05, 0.05, 0.10};   ///< linear body drag F_b = -D v_air_b [N s/m]
  double rotor_drag_n_s_m = 0.10;           ///< rotor (induced) drag at hover, in the rotor plane:
                                   ///< F_b = -k · mean(sqrt(T_i/T_hover)) · (v_x, v_y, 0) [N s/m]
  double ground_clearance_m = 0.10;      ///< body-origin height when resting on the ground [m]
  double max_touchdown_speed_mps = 1.0;  ///< faster downward speed at touchdown = crash [m/s]
  double max_touchdown_tilt_deg = 30.0;  ///< larger tilt at touchdown = crash [deg]

  void load(params::ParamReader& r);
  double hoverThrustPerMotorN() const { return mass_kg * gravity_mps2 / 4.0; }
};

/// Rotors: first-order thrust lag with separate spin-up/spin-down constants.
struct MotorParams {
  double max_thrust_n = 6.0;     ///< per rotor [N] (thrust/weight 1.63 with 1.5 kg)
  double min_thrust_n = 0.0;     ///< per rotor, idle [N]
  double tau_up_s = 0.0125;      ///< time constant when the command is above the thrust [s]
  double tau_down_s = 0.025;     ///< time constant when the command is below the thrust [s]
  double torque_coeff_m = 0.06;  ///< rotor reaction (yaw) torque per unit thrust [N m / N]

  void load(params::ParamReader& r);
};

/// PX4-like body-rate PID, in angular-acceleration units:
///   α_cmd = P ⊙ (ω_sp − ω) + I ⊙ ∫(ω_sp − ω) dt − D ⊙ dω/dt (derivative on the measurement,
///   low-passed, so setpoint steps do not kick), τ = J α_cmd + ω × J ω (gyroscopic feed-forward).
/// Ignoring motor lag, a P-only axis is first order with bandwidth P [rad/s]. The rate loop uses
/// the true body rate (no gyro noise) and runs at physics_hz.
struct RateControlParams {
  Vec3 p_1_s{20.0, 20.0, 8.0};            ///< P gain = α per rate error [1/s]
  Vec3 i_1_s2{10.0, 10.0, 4.0};           ///< I gain [1/s^2]
  Vec3 d{0.05, 0.05, 0.0};                ///< D gain on the measured angular acceleration [-]
  double d_cutoff_hz = 30.0;              ///< low-pass on the differentiated rate [Hz]
  Vec3 i_limit_rad_s2{20.0, 20.0, 10.0};  ///< anti-windup clamp of the I term [rad/s^2]
  bool gyroscopic_feedforward = true;     ///< add ω × J ω to the torque

  void load(params::ParamReader& r);
};

/// CONTROL handling and the built-in failsafe (hover, then land).
struct CommandParams {
  double timeout_s = 0.2;             ///< no valid CONTROL for longer -> failsafe [s]
  double thrust_min_mps2 = 0.0;       ///< commands outside [min, max] are rejected [m/s^2]
  double thrust_max_mps2 = 30.0;      ///< [m/s^2] (the mixer saturates at 4·6/1.5 = 16)
  double rate_max_rad_s = 15.0;       ///< |ω_i| above this is rejected [rad/s]
  double failsafe_hover_s = 2.0;      ///< hover this long after a timeout, then descend [s]
  double failsafe_descent_mps = 0.5;  ///< descent speed when landing [m/s]
  double attitude_gain_1_s = 6.0;  ///< failsafe/hover levelling: ω_sp = k · attitude error [1/s]
  double vertical_speed_gain_1_s =
      3.0;  ///< failsafe/hover: c = (g + k (v_z* − v_z)) / cos(tilt) [1/s]

  void load(params::ParamReader& r);
};

/// IMU (ADIS16448-like), velocity, heading, camera, truth and status streams. Latencies delay the
/// delivery; `utime` stays the measurement time. All noise can be switched off with noise_enabled.
struct SensorParams {
  bool noise_enabled = true;  ///< false: exact IMU/VELOCITY/HEADING (no noise, no biases)

  double imu_hz = 200.0;
  double imu_latency_s = 0.0;
  double gyro_noise_density_rad_s_sqrt_hz = 3.39e-4;  ///< white noise [rad/s/√Hz]
  double gyro_random_walk_rad_s2_sqrt_hz = 3.9e-5;    ///< bias random walk [rad/s^2/√Hz]
  double gyro_turn_on_bias_sigma_rad_s = 0.005;       ///< initial bias, 1-sigma per axis [rad/s]
  double accel_noise_density_m_s2_sqrt_hz = 4.0e-3;   ///< white noise [m/s^2/√Hz]
  double accel_random_walk_m_s3_sqrt_hz = 6.0e-3;     ///< bias random walk [m/s^3/√Hz]
  double accel_turn_on_bias_sigma_m_s2 = 0.05;        ///< initial bias, 1-sigma per axis [m/s^2]

  double velocity_hz = 50.0;
  double velocity_latency_s = 0.0;
  double velocity_sigma_mps = 0.05;  ///< white noise per body axis [m/s]

  double heading_hz = 50.0;
  double heading_latency_s = 0.0;
  double heading_sigma_deg = 1.0;  ///< white noise [deg]

  double camera_hz = 30.0;
  double camera_latency_s = 0.0;  ///< delivery delay after the exposure time [s]

  double truth_hz = 100.0;  ///< SIM_TRUTH rate [Hz] (>= 100)
  double status_hz = 10.0;  ///< SIM_STATUS rate [Hz]

  void load(params::ParamReader& r);
};

struct SimParams {
  int physics_hz = 1000;  ///< RK4 + rate-loop rate [Hz]; 1e6 / physics_hz must be an integer
  VehicleParams vehicle;
  MotorParams motors;
  RateControlParams rate_control;
  CommandParams command;
  SensorParams sensors;
  model::CameraIntrinsics camera;
  model::CameraMount camera_mount;
  RenderParams render;

  void load(params::ParamReader& r);
  std::int64_t physicsPeriodUs() const { return 1000000 / physics_hz; }
};

}  // namespace pcvpc::sim
