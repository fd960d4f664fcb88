#pragma once
/// @file
/// An independent truth generator for the estimator tests (no dependency on the simulator).
///
/// A smooth trajectory p_w(t) = c + A ⊙ sin(w t + φ) with yaw ψ(t) = ψ0 + B sin(w_ψ t + φ_ψ) is
/// turned into a full rigid-body motion by differential flatness: the thrust axis is
/// z_B ∥ p̈ − g_w, the yaw is ψ exactly (ZYX), ω_B is the central difference of the attitude
/// (h = 1e-4 s, error ≈ 1e-7 rad/s) and the specific force is R_wbᵀ (p̈ − g_w). Sensors follow
/// DESIGN §6 (ADIS16448-like IMU with bias random walk, body velocity, heading) and a tag detector
/// at 30 Hz with bearing/distance noise and a random processing latency.

#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include "pcvpc/heading_t.hpp"
#include "pcvpc/imu_t.hpp"
#include "pcvpc/model/camera.hpp"
#include "pcvpc/model/quaternion.hpp"
#include "pcvpc/tag_detection_t.hpp"
#include "pcvpc/velocity_t.hpp"

namespace pcvpc::estimator::testing {

using model::Quat;
using model::Vec3;

struct TrajectorySpec {
  Vec3 centre{-2.0, 0.0, 3.0};                                               ///< [m]
  Vec3 amplitude{0.0, 0.0, 0.0};                                             ///< [m]
  Vec3 omega{1.0, 1.0, 1.0};                                                 ///< [rad/s]
  Vec3 phase{0.0, 0.0, 0.0};                                                 ///< [rad]
  double yaw0 = 0.0, yaw_amplitude = 0.0, yaw_omega = 1.0, yaw_phase = 0.0;  ///< [rad], [rad/s]
  /// The oscillations are scaled by a quintic smoothstep r(t) from 0 at ramp_start_s to 1 at
  /// ramp_start_s + ramp_duration_s (0 duration: r ≡ 1), so a flight can start from hover.
  double ramp_start_s = 0.0, ramp_duration_s = 0.0;
};

/// Hover at the centre facing +x.
TrajectorySpec hoverSpec();
/// Aggressive: peak acceleration ≈ 7.3 m/s², peak body rate ≈ 2.7 rad/s, speed up to 2.8 m/s,
/// landmark (6, 0, 3) kept inside the default camera's image from around (−2, 0, 3).
TrajectorySpec aggressiveSpec();

struct Truth {
  double t = 0.0;
  Vec3 p_w, v_w, a_w;
  Quat q_wb;
  Vec3 omega_b;  ///< [rad/s]
  Vec3 f_b;      ///< specific force in B [m/s²]
};

class FlatTrajectory {
 public:
  explicit FlatTrajectory(const TrajectorySpec& spec) : spec_(spec) {}
  Truth at(double t) const;

 private:
  Quat attitude(double t) const;
  Vec3 accel(double t) const;
  /// r(t), ṙ(t), r̈(t) of the ramp.
  void ramp(double t, double* r, double* rd, double* rdd) const;
  TrajectorySpec spec_;
};

struct SensorConfig {
  double imu_rate_hz = 200.0, velocity_rate_hz = 50.0, heading_rate_hz = 50.0,
         camera_rate_hz = 30.0;
  double gyro_noise = 3.39e-4;                              ///< [rad/s/√Hz]
  double gyro_rw = 3.9e-5;                                  ///< [rad/s²/√Hz]
  double accel_noise = 4.0e-3;                              ///< [m/s²/√Hz]
  double accel_rw = 6.0e-3;                                 ///< [m/s³/√Hz]
  Vec3 gyro_bias0 = Vec3::Zero();                           ///< turn-on bias [rad/s]
  Vec3 accel_bias0 = Vec3::Zero();                          ///< turn-on bias [m/s²]
  double velocity_sigma = 0.05;                             ///< [m/s]
  double heading_sigma = 0.01745;                           ///< [rad]
  double bearing_sigma = 0.1 * M_PI / 180.0;                ///< per tangent axis [rad]
  double distance_sigma_rel = 0.01;                         ///< [-]
  double tag_latency_min_s = 0.0, tag_latency_max_s = 0.0;  ///< uniform [s]
  /// Windows [t0, t1) [s] in which the detector publishes detected = false.
  std::vector<std::pair<double, double>> tag_dropouts;
  double image_half_tan_x = 1.19, image_half_tan_y = 0.89;  ///< default camera's image edges [-]
  Vec3 landmark_p_w{6.0, 0.0, 3.0};
  /// Landmark (tag) frame L → W: upright, facing the start area (the simulator's default).
  Quat landmark_q_wl{0.5, -0.5, 0.5, -0.5};
  double orientation_sigma = 0.2 * M_PI / 180.0;  ///< PnP rotation noise per axis [rad]
  model::CameraMount mount;
};

/// One message as it reaches the estimator.
struct Event {
  enum class Kind { kImu, kVelocity, kHeading, kTag } kind;
  std::int64_t arrival_utime = 0;
  imu_t imu;
  velocity_t velocity;
  heading_t heading;
  tag_detection_t tag;
};

/// Landmark bearing n (unit, in C) and distance d [m] seen by the camera at truth x.
void landmarkInCamera(const Truth& x, const SensorConfig& cfg, Vec3* n_c, double* d);

class SyntheticFlight {
 public:
  SyntheticFlight(const TrajectorySpec& spec, const SensorConfig& cfg, std::uint64_t seed);

  /// All sensor messages with utime in [t0, t1] (start utime = t0 s), sorted by arrival (ties:
  /// IMU first). utime of sample k of a stream is t0 + k / rate.
  std::vector<Event> generate(double t0_s, double t1_s);
  const FlatTrajectory& trajectory() const { return traj_; }
  const SensorConfig& config() const { return cfg_; }
  /// True IMU biases at time t (recorded during generate()).
  Vec3 gyroBiasAt(std::int64_t utime) const;

 private:
  FlatTrajectory traj_;
  SensorConfig cfg_;
  std::mt19937_64 rng_;
  /// The orientation noise's own stream: the other streams' noise is what it was without it.
  std::mt19937_64 orientation_rng_;
  std::vector<std::pair<std::int64_t, Vec3>> gyro_bias_log_;
};

inline std::int64_t toUtime(double t_s) {
  return static_cast<std::int64_t>(std::llround(t_s * 1e6));
}
inline double toSeconds(std::int64_t utime) { return 1e-6 * static_cast<double>(utime); }

}  // namespace pcvpc::estimator::testing
