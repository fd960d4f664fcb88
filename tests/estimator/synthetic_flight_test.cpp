// The truth generator is itself an oracle, so it is checked first: kinematic consistency by finite
// differences and by integrating its own rates, and the envelope the issue asks for.
#include <gtest/gtest.h>

#include "pcvpc/model/bearing.hpp"
#include "synthetic_flight.hpp"

namespace pcvpc::estimator::testing {
namespace {

TrajectorySpec rampedAggressive() {
  TrajectorySpec s = aggressiveSpec();
  s.ramp_start_s = 1.0;
  s.ramp_duration_s = 2.0;
  return s;
}

TEST(SyntheticFlight, VelocityAndAccelerationAreDerivativesOfPosition) {
  const FlatTrajectory traj(rampedAggressive());
  const double h = 1e-5;
  for (double t = 0.3; t < 8.0; t += 0.37) {  // across the ramp and after it
    const Truth x = traj.at(t);
    const Vec3 v_fd = (traj.at(t + h).p_w - traj.at(t - h).p_w) / (2 * h);
    const Vec3 a_fd = (traj.at(t + h).v_w - traj.at(t - h).v_w) / (2 * h);
    EXPECT_LT((v_fd - x.v_w).norm(), 1e-6) << "t=" << t;
    EXPECT_LT((a_fd - x.a_w).norm(), 1e-5) << "t=" << t;
  }
}

TEST(SyntheticFlight, RatesIntegrateToTheAttitudeAndThrustIsAlongBodyZ) {
  const FlatTrajectory traj(rampedAggressive());
  // RK4 of q̇ = ½ q ⊗ (0, ω_b) with the generator's ω_b over 5 s must reproduce q(t).
  Quat q = traj.at(0.0).q_wb;
  const double dt = 1e-3;
  auto qdot = [](const Quat& qq, const Vec3& w) {
    Quat r = qq * Quat(0, w.x(), w.y(), w.z());
    r.coeffs() *= 0.5;
    return r;
  };
  for (double t = 0.0; t < 5.0 - 1e-9; t += dt) {
    const Vec3 w0 = traj.at(t).omega_b, wm = traj.at(t + dt / 2).omega_b,
               w1 = traj.at(t + dt).omega_b;
    Quat k1 = qdot(q, w0);
    Quat q2 = q;
    q2.coeffs() += 0.5 * dt * k1.coeffs();
    Quat k2 = qdot(q2, wm);
    Quat q3 = q;
    q3.coeffs() += 0.5 * dt * k2.coeffs();
    Quat k3 = qdot(q3, wm);
    Quat q4 = q;
    q4.coeffs() += dt * k3.coeffs();
    Quat k4 = qdot(q4, w1);
    q.coeffs() += dt / 6.0 * (k1.coeffs() + 2 * k2.coeffs() + 2 * k3.coeffs() + k4.coeffs());
    q.normalize();
  }
  const Truth x = traj.at(5.0);
  EXPECT_LT(model::quatLog(x.q_wb * q.conjugate()).norm(), 1e-6);
  for (double t = 0.0; t < 6.0; t += 0.5) {
    const Truth y = traj.at(t);
    EXPECT_LT(y.f_b.head<2>().norm(), 1e-9);  // flatness: thrust only along z_B
    EXPECT_NEAR(y.f_b.z(), (y.a_w + Vec3(0, 0, 9.81)).norm(), 1e-9);
  }
}

TEST(SyntheticFlight, AggressiveSpecMeetsTheIssueEnvelopeAndKeepsTheTagInView) {
  const FlatTrajectory traj(aggressiveSpec());
  SensorConfig cfg;
  double max_acc = 0, max_rate = 0, max_sx = 0, max_sy = 0;
  for (double t = 0.0; t < 30.0; t += 0.005) {
    const Truth x = traj.at(t);
    max_acc = std::max(max_acc, x.a_w.norm());
    max_rate = std::max(max_rate, x.omega_b.norm());
    Vec3 n;
    double d;
    landmarkInCamera(x, cfg, &n, &d);
    max_sx = std::max(max_sx, std::abs(n.x() / n.z()));
    max_sy = std::max(max_sy, std::abs(n.y() / n.z()));
  }
  EXPECT_GE(max_acc, 6.0);
  EXPECT_GE(max_rate, 2.0);
  EXPECT_LT(max_sx, cfg.image_half_tan_x);
  EXPECT_LT(max_sy, cfg.image_half_tan_y);
}

TEST(SyntheticFlight, TagDetectionsHaveTheConfiguredNoiseAndLatency) {
  SensorConfig cfg;
  cfg.tag_latency_min_s = 0.03;
  cfg.tag_latency_max_s = 0.06;
  SyntheticFlight flight(aggressiveSpec(), cfg, 3);
  const auto ev = flight.generate(10.0, 40.0);
  double sb = 0, sd = 0, lat_min = 1, lat_max = 0;
  int n = 0;
  for (const Event& e : ev) {
    if (e.kind != Event::Kind::kTag || !e.tag.detected) continue;
    const Truth x = flight.trajectory().at(toSeconds(e.tag.utime));
    Vec3 nt;
    double d;
    landmarkInCamera(x, cfg, &nt, &d);
    const Vec3 nm = model::bearingOf(model::fromWxyz(e.tag.q_cl));
    sb += std::pow(std::atan2(nm.cross(nt).norm(), nm.dot(nt)), 2);
    sd += std::pow((e.tag.distance - d) / d, 2);
    const double lat = toSeconds(e.tag.processed_utime - e.tag.utime);
    lat_min = std::min(lat_min, lat);
    lat_max = std::max(lat_max, lat);
    ++n;
  }
  ASSERT_GT(n, 850);
  // The angle of a 2-D isotropic error has RMS √2 σ.
  EXPECT_NEAR(std::sqrt(sb / n), std::sqrt(2.0) * cfg.bearing_sigma, 0.1 * cfg.bearing_sigma);
  EXPECT_NEAR(std::sqrt(sd / n), cfg.distance_sigma_rel, 0.1 * cfg.distance_sigma_rel);
  EXPECT_GE(lat_min, 0.03 - 1e-6);
  EXPECT_LE(lat_max, 0.06 + 1e-6);
  EXPECT_GT(lat_max - lat_min, 0.025);
}

}  // namespace
}  // namespace pcvpc::estimator::testing
