#include "synthetic_flight.hpp"

#include <algorithm>
#include <cmath>

#include "pcvpc/model/bearing.hpp"

namespace pcvpc::estimator::testing {

namespace {
constexpr double kG = 9.81;
}

TrajectorySpec hoverSpec() { return TrajectorySpec{}; }

TrajectorySpec aggressiveSpec() {
  TrajectorySpec s;
  s.centre = Vec3(-2.0, 0.0, 3.0);
  s.amplitude = Vec3(0.7, 1.3, 0.3);
  s.omega = Vec3(2.3, 2.1, 2.9);
  s.phase = Vec3(0.0, 0.5, 1.0);
  s.yaw0 = 0.0;
  s.yaw_amplitude = 0.45;
  s.yaw_omega = 3.6;
  s.yaw_phase = 0.3;
  return s;
}

void FlatTrajectory::ramp(double t, double* r, double* rd, double* rdd) const {
  const double T = spec_.ramp_duration_s;
  if (T <= 0.0) {
    *r = 1.0;
    *rd = *rdd = 0.0;
    return;
  }
  const double s = std::clamp((t - spec_.ramp_start_s) / T, 0.0, 1.0);
  const bool inside = s > 0.0 && s < 1.0;
  *r = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
  *rd = inside ? 30.0 * s * s * (1.0 - s) * (1.0 - s) / T : 0.0;
  *rdd = inside ? 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (T * T) : 0.0;
}

Vec3 FlatTrajectory::accel(double t) const {
  double r, rd, rdd;
  ramp(t, &r, &rd, &rdd);
  Vec3 a;
  for (int i = 0; i < 3; ++i) {
    const double w = spec_.omega[i], A = spec_.amplitude[i];
    const double arg = w * t + spec_.phase[i];
    // d²/dt² [r A sin(arg)]
    a[i] = A * (rdd * std::sin(arg) + 2.0 * rd * w * std::cos(arg) - r * w * w * std::sin(arg));
  }
  return a;
}

Quat FlatTrajectory::attitude(double t) const {
  const Vec3 thrust = accel(t) + Vec3(0, 0, kG);
  const Vec3 z_b = thrust.normalized();
  double r, rd, rdd;
  ramp(t, &r, &rd, &rdd);
  const double yaw =
      spec_.yaw0 + r * spec_.yaw_amplitude * std::sin(spec_.yaw_omega * t + spec_.yaw_phase);
  // R = Rz(ψ) Ry(θ) Rx(φ): Rz(−ψ) z_B = (cos φ sin θ, −sin φ, cos φ cos θ).
  const Vec3 z = Eigen::AngleAxisd(-yaw, Vec3::UnitZ()) * z_b;
  const double pitch = std::atan2(z.x(), z.z());
  const double roll = std::asin(std::clamp(-z.y(), -1.0, 1.0));
  return model::fromEulerZyx(roll, pitch, yaw);
}

Truth FlatTrajectory::at(double t) const {
  Truth x;
  x.t = t;
  double r, rd, rdd;
  ramp(t, &r, &rd, &rdd);
  for (int i = 0; i < 3; ++i) {
    const double w = spec_.omega[i], A = spec_.amplitude[i];
    const double arg = w * t + spec_.phase[i];
    x.p_w[i] = spec_.centre[i] + r * A * std::sin(arg);
    x.v_w[i] = A * (rd * std::sin(arg) + r * w * std::cos(arg));
  }
  x.a_w = accel(t);
  x.q_wb = attitude(t);
  constexpr double h = 1e-4;
  const Quat q0 = attitude(t - h);
  const Quat q1 = attitude(t + h);
  x.omega_b = model::quatLog(q0.conjugate() * q1) / (2.0 * h);
  x.f_b = x.q_wb.conjugate() * (x.a_w + Vec3(0, 0, kG));
  return x;
}

void landmarkInCamera(const Truth& x, const SensorConfig& cfg, Vec3* n_c, double* d) {
  const Vec3 p_cam = x.p_w + x.q_wb * cfg.mount.p_cb_b;
  const Quat q_wc = x.q_wb * cfg.mount.q_bc;
  const Vec3 p_c = q_wc.conjugate() * (cfg.landmark_p_w - p_cam);
  *d = p_c.norm();
  *n_c = p_c / *d;
}

SyntheticFlight::SyntheticFlight(const TrajectorySpec& spec, const SensorConfig& cfg,
                                 std::uint64_t seed)
    : traj_(spec), cfg_(cfg), rng_(seed), orientation_rng_(seed ^ 0x5bd1e995u) {}

Vec3 SyntheticFlight::gyroBiasAt(std::int64_t utime) const {
  auto it = std::upper_bound(
      gyro_bias_log_.begin(), gyro_bias_log_.end(), utime,
      [](std::int64_t t, const std::pair<std::int64_t, Vec3>& e) { return t < e.first; });
  if (it == gyro_bias_log_.begin()) return cfg_.gyro_bias0;
  return std::prev(it)->second;
}

std::vector<Event> SyntheticFlight::generate(double t0, double t1) {
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const auto randn3 = [&]() { return Vec3(N(rng_), N(rng_), N(rng_)); };
  std::vector<Event> ev;

  // IMU with bias random walk.
  const double dt = 1.0 / cfg_.imu_rate_hz;
  Vec3 bg = cfg_.gyro_bias0, ba = cfg_.accel_bias0;
  gyro_bias_log_.clear();
  for (int k = 0;; ++k) {
    const double t = t0 + k * dt;
    if (t > t1 + 1e-9) break;
    const Truth x = traj_.at(t);
    Event e;
    e.kind = Event::Kind::kImu;
    e.imu.utime = toUtime(t);
    const Vec3 g = x.omega_b + bg + cfg_.gyro_noise / std::sqrt(dt) * randn3();
    const Vec3 a = x.f_b + ba + cfg_.accel_noise / std::sqrt(dt) * randn3();
    for (int i = 0; i < 3; ++i) {
      e.imu.gyro[i] = g[i];
      e.imu.accel[i] = a[i];
    }
    e.arrival_utime = e.imu.utime;
    ev.push_back(e);
    gyro_bias_log_.emplace_back(e.imu.utime, bg);
    bg += cfg_.gyro_rw * std::sqrt(dt) * randn3();
    ba += cfg_.accel_rw * std::sqrt(dt) * randn3();
  }
  // Body velocity.
  for (int k = 0;; ++k) {
    const double t = t0 + k / cfg_.velocity_rate_hz;
    if (t > t1 + 1e-9) break;
    const Truth x = traj_.at(t);
    const Vec3 v_b = x.q_wb.conjugate() * x.v_w + cfg_.velocity_sigma * randn3();
    Event e;
    e.kind = Event::Kind::kVelocity;
    e.velocity.utime = toUtime(t);
    for (int i = 0; i < 3; ++i) e.velocity.v_body[i] = v_b[i];
    e.velocity.sigma = cfg_.velocity_sigma;
    e.arrival_utime = e.velocity.utime;
    ev.push_back(e);
  }
  // Heading.
  for (int k = 0;; ++k) {
    const double t = t0 + k / cfg_.heading_rate_hz;
    if (t > t1 + 1e-9) break;
    const Truth x = traj_.at(t);
    double yaw = model::yawOf(x.q_wb) + cfg_.heading_sigma * N(rng_);
    yaw = std::atan2(std::sin(yaw), std::cos(yaw));
    Event e;
    e.kind = Event::Kind::kHeading;
    e.heading.utime = toUtime(t);
    e.heading.yaw = yaw;
    e.heading.sigma = cfg_.heading_sigma;
    e.arrival_utime = e.heading.utime;
    ev.push_back(e);
  }
  // Tag detections at the image time, delivered after the processing latency.
  for (int k = 0;; ++k) {
    const double t = t0 + k / cfg_.camera_rate_hz;
    if (t > t1 + 1e-9) break;
    const Truth x = traj_.at(t);
    Vec3 n;
    double d;
    landmarkInCamera(x, cfg_, &n, &d);
    Event e;
    e.kind = Event::Kind::kTag;
    tag_detection_t& m = e.tag;
    m = tag_detection_t{};
    m.utime = toUtime(t);
    const double latency =
        cfg_.tag_latency_min_s + (cfg_.tag_latency_max_s - cfg_.tag_latency_min_s) * U(rng_);
    m.processed_utime = m.utime + toUtime(latency);
    m.image_seq = k;
    // Not detected outside the default camera's image (|x/z| ≤ 1.19, |y/z| ≤ 0.89).
    bool dropped = n.z() <= 0.1 || std::abs(n.x() / n.z()) > cfg_.image_half_tan_x ||
                   std::abs(n.y() / n.z()) > cfg_.image_half_tan_y;
    for (const auto& w : cfg_.tag_dropouts) dropped = dropped || (t >= w.first && t < w.second);
    m.detected = !dropped;
    m.reason = dropped ? "no_tag" : "";
    m.tag_id = dropped ? -1 : 0;
    m.q_cl[0] = 1.0;
    m.q_ct[0] = 1.0;
    if (!dropped) {
      // Bearing noise: a random small rotation about the two tangent axes of n.
      const Eigen::Matrix<double, 3, 2> Nb = model::tangentBasisOf(model::bearingQuatFromVector(n));
      const Vec3 theta = Nb * (cfg_.bearing_sigma * Eigen::Vector2d(N(rng_), N(rng_)));
      const Vec3 n_meas = model::quatExp(theta) * n;
      const double d_meas = d * (1.0 + cfg_.distance_sigma_rel * N(rng_));
      model::toWxyz(model::bearingQuatFromVector(n_meas), m.q_cl);
      for (int i = 0; i < 3; ++i) {
        m.bearing[i] = n_meas[i];
        m.p_c[i] = d_meas * n_meas[i];
      }
      m.distance = d_meas;
      // The tag's orientation in C: R_cb R_bw R_wl, times a small random rotation.
      const Quat q_ct = cfg_.mount.q_bc.conjugate() * x.q_wb.conjugate() * cfg_.landmark_q_wl;
      const Vec3 e(N(orientation_rng_), N(orientation_rng_), N(orientation_rng_));
      model::toWxyz((model::quatExp(cfg_.orientation_sigma * e) * q_ct).normalized(), m.q_ct);
    }
    e.arrival_utime = m.processed_utime;
    ev.push_back(e);
  }
  std::stable_sort(ev.begin(), ev.end(), [](const Event& a, const Event& b) {
    if (a.arrival_utime != b.arrival_utime) return a.arrival_utime < b.arrival_utime;
    return static_cast<int>(a.kind) < static_cast<int>(b.kind);
  });
  return ev;
}

}  // namespace pcvpc::estimator::testing
