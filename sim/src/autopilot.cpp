#include "pcvpc/sim/autopilot.hpp"

#include <algorithm>
#include <cmath>

namespace pcvpc::sim {

void AttitudeFilter::update(const Vec3& gyro_b, const Vec3& accel_b, double dt_s) {
  Vec3 e = Vec3::Zero();
  const double f = accel_b.norm();
  w_ = 0.0;
  if (f > 1e-6 && p_.accel_gate_mps2 > 0.0) {
    w_ = std::clamp(1.0 - std::fabs(f - p_.gravity_mps2) / p_.accel_gate_mps2, 0.0, 1.0);
    const Vec3 up_b = q_wb_.conjugate() * Vec3::UnitZ();  // estimated "up" in B
    e = w_ * (accel_b / f).cross(up_b);                   // rotates the estimate toward f
  }
  b_g_ -= p_.ki_1_s2 * e * dt_s;
  const Vec3 omega = gyro_b - b_g_ + p_.kp_1_s * e;
  const double angle = omega.norm() * dt_s;
  if (angle > 0.0) {
    q_wb_ = q_wb_ * Quat(Eigen::AngleAxisd(angle, omega.normalized()));
    q_wb_.normalize();
  }
}

void Barometer::propagate(double z_true_m, double dt_s) {
  if (p_.lag_s <= 0.0) {
    y_ = z_true_m;
    return;
  }
  // Exact discretisation of the first-order lag for a held input.
  y_ += (1.0 - std::exp(-dt_s / p_.lag_s)) * (z_true_m - y_);
}

double Barometer::sample() {
  b_ += p_.bias_random_walk_m_sqrt_s * std::sqrt(1.0 / p_.rate_hz) * rng_.normal();
  return y_ + b_ + p_.noise_sigma_m * rng_.normal();
}

void VerticalFilter::predict(double a_z_mps2, double dt_s) {
  const double a = a_z_mps2 - b_;
  h_ += v_ * dt_s + 0.5 * a * dt_s * dt_s;
  v_ += a * dt_s;
}

void VerticalFilter::correct(double z_baro_m, double dt_s) {
  const double r = z_baro_m - h_;
  h_ += 3.0 * w_ * dt_s * r;
  v_ += 3.0 * w_ * w_ * dt_s * r;
  b_ -= w_ * w_ * w_ * dt_s * r;
}

}  // namespace pcvpc::sim
