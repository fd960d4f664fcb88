#pragma once
/// @file
/// The flight-controller board's own state estimate (the sim's autopilot flies on it, never on the
/// true state): an attitude filter on the board's IMU, a barometer model, and a vertical filter
/// fusing the barometer with the accelerometer. Plain classes, no LCM; docs/sim_autopilot.md says
/// how they are built and tuned.

#include <cstdint>

#include "pcvpc/model/quaternion.hpp"
#include "pcvpc/sim/sensors.hpp"

namespace pcvpc::sim {

using model::Quat;
using model::Vec3;

/// Mahony complementary filter (Mahony, Hamel, Pflimlin 2008, explicit complementary filter with
/// bias): the gyro propagates q_wb; the accelerometer's specific-force direction corrects the tilt
/// toward "up" (e_z in W), q̇ = ½ q ⊗ (ω_m − b̂ + k_p e), ḃ = −k_i e with
/// e = f̂_b × (q⁻¹ e_z) (f̂ the unit specific force in B). On a multirotor the specific force is
/// the thrust axis, not gravity, whenever the vehicle accelerates; the correction is therefore
/// weighted by w = clamp(1 − |‖f‖ − g| / gate, 0, 1), which drops it in manoeuvres (‖f‖ = g /
/// cos(tilt) in an accelerating tilt, √(g² + a²) in a turn) and keeps gyro integration. Yaw is not
/// observable here and follows the gyro alone.
class AttitudeFilter {
 public:
  struct Params {
    double kp_1_s = 0.5;            ///< proportional gain on the tilt error [1/s]
    double ki_1_s2 = 0.05;          ///< integral (gyro bias) gain [1/s^2]
    double accel_gate_mps2 = 0.5;   ///< |‖f‖ − g| at which the accelerometer weight reaches 0 [m/s^2]
    double gravity_mps2 = 9.81;     ///< |g| [m/s^2]
  };
  AttitudeFilter() = default;
  AttitudeFilter(const Params& p, const Quat& q_wb0) : p_(p), q_wb_(q_wb0.normalized()) {}

  /// One IMU sample: gyro [rad/s] and specific force [m/s^2], both in B, over dt [s].
  void update(const Vec3& gyro_b, const Vec3& accel_b, double dt_s);
  const Quat& attitude() const { return q_wb_; }
  const Vec3& gyroBias() const { return b_g_; }
  /// Weight the last accelerometer sample had (0: gyro only) [-].
  double accelWeight() const { return w_; }

 private:
  Params p_;
  Quat q_wb_ = Quat::Identity();
  Vec3 b_g_ = Vec3::Zero();
  double w_ = 0.0;
};

/// Barometric altitude: the true altitude through a first-order lag (the sensor's pressure
/// filtering and port dynamics), plus a bias random walk and white noise:
///   ẏ = (z − y) / τ,  b_{k+1} = b_k + σ_rw √T n_k,  z_baro = y + b + σ n'.
class Barometer {
 public:
  struct Params {
    double rate_hz = 50.0;                    ///< sample rate [Hz]
    double noise_sigma_m = 0.1;               ///< white noise, 1-sigma [m]
    double bias_random_walk_m_sqrt_s = 0.01;  ///< bias random walk [m/√s]
    double lag_s = 0.03;                      ///< first-order lag time constant [s]
  };
  Barometer() = default;
  Barometer(const Params& p, std::uint64_t seed, double z0_m) : p_(p), rng_(seed), y_(z0_m) {}

  /// Advances the lag by dt [s] with the true altitude z [m] (call every physics step).
  void propagate(double z_true_m, double dt_s);
  /// Draws one measurement (call at rate_hz; advances the bias walk by 1 / rate_hz) [m].
  double sample();
  double bias() const { return b_; }
  /// The lagged altitude before bias and noise [m].
  double lagged() const { return y_; }
  const Params& params() const { return p_; }

 private:
  Params p_;
  GaussianRng rng_{0};
  double y_ = 0.0;
  double b_ = 0.0;
};

/// Altitude, vertical speed and accelerometer bias from the world-vertical specific force and the
/// barometer: a third-order complementary filter
///   ĥ̇ = v̂ + L1 r,  v̂̇ = a_z − b̂ + L2 r,  b̂̇ = −L3 r,  r = z_baro − ĥ,
/// whose error dynamics s³ + L1 s² + L2 s + L3 have a triple pole at −ω (L1 = 3ω, L2 = 3ω²,
/// L3 = ω³): the accelerometer carries the vertical speed above ω, the barometer below, and a
/// constant accelerometer bias leaves no steady-state speed error.
class VerticalFilter {
 public:
  VerticalFilter() = default;
  VerticalFilter(double bandwidth_rad_s, double h0_m, double v0_mps)
      : w_(bandwidth_rad_s), h_(h0_m), v_(v0_mps) {}

  /// Propagates with the vertical acceleration a_z (world z, gravity removed) over dt [s].
  void predict(double a_z_mps2, double dt_s);
  /// Corrects with a barometer altitude [m]; dt_s the time since the previous one [s].
  void correct(double z_baro_m, double dt_s);
  double altitude() const { return h_; }
  double verticalSpeed() const { return v_; }
  double accelBias() const { return b_; }

 private:
  double w_ = 1.0;
  double h_ = 0.0, v_ = 0.0, b_ = 0.0;
};

}  // namespace pcvpc::sim
