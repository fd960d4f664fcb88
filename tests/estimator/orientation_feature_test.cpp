// The landmark's orientation q_ct as a feature: its image dynamics against the geometry of a
// camera on a rotating body (finite differences of R_cb R_bw(t) R_wt), the open-loop propagation
// against the same geometry, and the first-order PnP noise against Monte Carlo runs of the
// perception's PnP on noisy corners.
#include <gtest/gtest.h>

#include <iostream>
#include <random>

#include "pcvpc/estimator/error_state_filter.hpp"
#include "pcvpc/model/camera.hpp"
#include "pcvpc/perception/tag_pose.hpp"
#include "scenario.hpp"
#include "synthetic_flight.hpp"

namespace pcvpc::estimator {
namespace {

using testing::FlatTrajectory;
using testing::Truth;

/// A landmark frame L → W that is not aligned with anything (a yawed, slightly tilted tag).
const Quat kQwt = (Quat(Eigen::AngleAxisd(0.5, Vec3::UnitZ())) *
                   Quat(Eigen::AngleAxisd(0.1, Vec3::UnitX())) * Quat(0.5, -0.5, 0.5, -0.5))
                      .normalized();

/// The geometry: q_ct(t) = q_cb ⊗ q_wb(t)⁻¹ ⊗ q_wt, as (w, x, y, z).
Eigen::Vector4d qctOf(const Truth& x, const model::CameraMount& mount) {
  const Quat q = mount.q_bc.conjugate() * x.q_wb.conjugate() * kQwt;
  return Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
}

Quat quatOf(const Eigen::Vector4d& v) { return Quat(v[0], v[1], v[2], v[3]); }

TEST(OrientationFeature, DynamicsMatchFiniteDifferencesOfTheLandmarkGeometry) {
  const FlatTrajectory traj(testing::aggressiveSpec());
  const ErrorStateFilter filter{EstimatorParams{}};
  const model::CameraMount& mount = filter.model().mount();
  const double h = 1e-5;
  double worst_rel = 0.0, worst_right_rel = 1e9;
  for (double t = 1.0; t < 6.0; t += 0.37) {
    const Truth x = traj.at(t);
    const Eigen::Vector4d fd =
        (qctOf(traj.at(t + h), mount) - qctOf(traj.at(t - h), mount)) / (2 * h);
    const Quat q_ct = quatOf(qctOf(x, mount));
    const Eigen::Vector4d rate = filter.orientationRate(q_ct, x.omega_b);
    ASSERT_GT(fd.norm(), 0.05) << "the body must rotate at t = " << t;
    worst_rel = std::max(worst_rel, (rate - fd).norm() / fd.norm());
    // The rate multiplied on the RIGHT (as if ω_c were expressed in L) is a different, wrong
    // model: the check can tell them apart.
    const Vec3 w_c = mount.q_bc.conjugate() * x.omega_b;
    const Quat wrong = q_ct * Quat(0.0, -w_c.x(), -w_c.y(), -w_c.z());
    const Eigen::Vector4d right = 0.5 * Eigen::Vector4d(wrong.w(), wrong.x(), wrong.y(), wrong.z());
    worst_right_rel = std::min(worst_right_rel, (right - fd).norm() / fd.norm());
  }
  EXPECT_LT(worst_rel, 1e-6);
  EXPECT_GT(worst_right_rel, 0.05);
}

TEST(OrientationFeature, PropagationFollowsTheLandmarkGeometry) {
  // Noise-free IMU (mid-point samples, as the estimator feeds them) for 2 s of aggressive flight.
  const FlatTrajectory traj(testing::aggressiveSpec());
  const ErrorStateFilter filter{EstimatorParams{}};
  const model::CameraMount& mount = filter.model().mount();
  const double t0 = 3.0, dt = 0.005;
  const Truth x0 = traj.at(t0);
  NominalState s;
  s.v_w = x0.v_w;
  s.q_wb = x0.q_wb;
  s.q_ct = quatOf(qctOf(x0, mount));
  s.has_orientation = true;
  double worst = 0.0;
  for (int k = 0; k < 400; ++k) {
    const Truth xm = traj.at(t0 + (k + 0.5) * dt);
    s = filter.propagateNominal(s, xm.omega_b, xm.f_b, dt);
    const Quat truth = quatOf(qctOf(traj.at(t0 + (k + 1) * dt), mount));
    worst = std::max(worst, s.q_ct.angularDistance(truth));
  }
  EXPECT_LT(worst, 2e-4);                                            // rad, open loop over 2 s
  EXPECT_GT(quatOf(qctOf(x0, mount)).angularDistance(s.q_ct), 0.1);  // and it did rotate
}

TEST(OrientationFeature, CovariancePropagationIsTheRotationOfTheError) {
  // δφ̇ = −[ω_c]× δφ: a perturbed state propagated with the same rates keeps its error rotated by
  // Exp(−ω_c dt), which is what P_ct is transported with.
  const ErrorStateFilter filter{EstimatorParams{}};
  NominalState x;
  x.q_ct = Quat(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()));
  x.has_orientation = true;
  const Vec3 dphi(1e-4, -2e-4, 0.5e-4);
  NominalState xp = x;
  xp.q_ct = model::quatExp(dphi) * x.q_ct;
  const Vec3 gyro(0.9, -1.4, 0.6), accel(0, 0, 9.81);
  const double dt = 0.01;
  const NominalState a = filter.propagateNominal(x, gyro, accel, dt);
  const NominalState b = filter.propagateNominal(xp, gyro, accel, dt);
  const Vec3 dphi_next = model::quatLog(b.q_ct * a.q_ct.conjugate());
  const Vec3 w_c = filter.model().mount().q_bc.conjugate() * gyro;
  const Vec3 expected = model::quatExp(-dt * w_c) * dphi;
  EXPECT_LT((dphi_next - expected).norm(), 1e-6 * dphi.norm());
  // And the filter transports P_ct the same way (the noise added is isotropic).
  FilterState s;
  s.x = x;
  s.P_ct = (dphi * dphi.transpose()) * 1e4 + 1e-12 * Mat3::Identity();
  filter.propagate(s, gyro, accel, dt);
  const Mat3 R = model::quatExp(-dt * w_c).toRotationMatrix();
  const Mat3 expected_P =
      R * ((dphi * dphi.transpose()) * 1e4 + 1e-12 * Mat3::Identity()) * R.transpose();
  const EstimatorParams& prm = filter.params();
  const double q = (prm.gyro_noise_rad_s_sqrt_hz * prm.gyro_noise_rad_s_sqrt_hz +
                    prm.feature_orientation_rw_rad_sqrt_s * prm.feature_orientation_rw_rad_sqrt_s) *
                   dt;
  EXPECT_LT((s.P_ct - expected_P - q * Mat3::Identity()).norm(), 1e-12);
}

TEST(OrientationFeature, PnpNoiseMatchesMonteCarloOfThePerceptionPnp) {
  // A 1 m tag 3 m in front of the default camera, nearly face-on; corners with Gaussian pixel
  // noise σ_px through the perception's PnP. The sample covariance of the rotation error, in the
  // tag frame, against orientationNoise with σ_a = σ_px / f.
  const model::CameraIntrinsics k;
  const model::PinholeCamera camera(k);
  const double sigma_px = 0.3, d = 3.0;
  EstimatorParams prm;
  prm.tag_corner_sigma_rad = sigma_px / k.fx_px;
  prm.tag_size_m = 1.0;
  const ErrorStateFilter filter(prm);
  const Quat q_ct = Quat(Eigen::AngleAxisd(0.08, Vec3(0.3, 1.0, 0.0).normalized()));
  const Vec3 p_c(0.2, -0.1, d);
  const auto obj = perception::tagObjectPoints(1.0);
  std::array<model::Vec2, 4> clean;
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(camera.project(q_ct * obj[i] + p_c, &clean[i]));
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, sigma_px);
  Mat3 C = Mat3::Zero();
  const int n = 2000;
  int used = 0;
  for (int trial = 0; trial < n; ++trial) {
    std::array<model::Vec2, 4> c = clean;
    for (auto& px : c) px += model::Vec2(noise(rng), noise(rng));
    const perception::TagPose pose =
        perception::solveTagPose(c, camera, 1.0, perception::PoseMethod::kIppe);
    if (!pose.ok) continue;
    // Error in the tag frame: q_meas = q_ct ⊗ Exp(e_t).
    const Vec3 e_t = model::quatLog(q_ct.conjugate() * pose.q_ct);
    C += e_t * e_t.transpose();
    ++used;
  }
  ASSERT_GT(used, n * 9 / 10);
  C /= used;
  const Mat3 R_ct = q_ct.toRotationMatrix();
  const Mat3 model_t = R_ct.transpose() * filter.orientationNoise(q_ct, p_c.norm()) * R_ct;
  for (int i = 0; i < 3; ++i) {
    const double ratio = std::sqrt(C(i, i) / model_t(i, i));
    std::cout << "tag axis " << i << ": Monte Carlo σ " << std::sqrt(C(i, i))
              << " rad, first order " << std::sqrt(model_t(i, i)) << " rad\n";
    EXPECT_GT(ratio, 0.7) << "axis " << i << ": Monte Carlo σ " << std::sqrt(C(i, i))
                          << " vs first order " << std::sqrt(model_t(i, i));
    EXPECT_LT(ratio, 1.3) << "axis " << i << ": Monte Carlo σ " << std::sqrt(C(i, i))
                          << " vs first order " << std::sqrt(model_t(i, i));
  }
}

/// Orientation error statistics of the estimator over a synthetic flight against the geometry.
struct OrientationScore {
  int n = 0, within_3_sigma = 0;
  double sum_sq = 0.0, worst = 0.0;
  double rmsDeg() const { return std::sqrt(sum_sq / std::max(n, 1)) * 180.0 / M_PI; }
};

OrientationScore flyOrientation(bool tags_stamped_at_arrival) {
  // The estimator's accuracy flight (hover, ramp, 8 s aggressive), detections 30–60 ms late.
  constexpr double kT0 = 100.0, kFrom = kT0 + 3.0, kTo = kFrom + 8.0;
  testing::TrajectorySpec spec = testing::aggressiveSpec();
  spec.ramp_start_s = kT0 + 1.0;
  spec.ramp_duration_s = 2.0;
  testing::SensorConfig cfg;
  cfg.tag_latency_min_s = 0.03;
  cfg.tag_latency_max_s = 0.06;
  testing::SyntheticFlight flight(spec, cfg, 5);
  std::vector<testing::Event> ev = flight.generate(kT0, kTo);
  if (tags_stamped_at_arrival) {
    // Negative control: a detection treated as if its image were taken when it arrived.
    for (testing::Event& e : ev) {
      if (e.kind == testing::Event::Kind::kTag) e.tag.utime = e.tag.processed_utime;
    }
  }
  VelocityAttitudeFeatureEstimator est{EstimatorParams{}};
  OrientationScore sc;
  testing::run(est, ev, kFrom, kTo, [&](const testing::Event& e) {
    const std::optional<Estimate> x = est.estimate(e.imu.utime);
    if (!x || !x->orientation_valid) return;
    const Truth t = flight.trajectory().at(testing::toSeconds(e.imu.utime));
    const Quat truth = cfg.mount.q_bc.conjugate() * t.q_wb.conjugate() * cfg.landmark_q_wl;
    const double err = x->q_ct.angularDistance(truth);
    ++sc.n;
    sc.sum_sq += err * err;
    sc.worst = std::max(sc.worst, err);
    sc.within_3_sigma += err <= 3.0 * x->sigma_q_ct_rad;
  });
  return sc;
}

TEST(OrientationFeature, DelayedDetectionsAreFusedAtTheirImageTime) {
  // The TAG arrives 30–60 ms after its image; the estimator rolls back, fuses q_ct at the image
  // time and replays the IMU, as for the bearing. The fused orientation then follows the geometry
  // during aggressive rotation; stamping the detections at their arrival instead (the rotation
  // over the latency left out) is far worse.
  const OrientationScore ok = flyOrientation(false);
  const OrientationScore late = flyOrientation(true);
  std::cout << "q_ct over 8 s of aggressive flight: RMS " << ok.rmsDeg() << "°, worst "
            << ok.worst * 180.0 / M_PI << "°, " << ok.within_3_sigma << "/" << ok.n
            << " within 3σ; stamped at arrival: RMS " << late.rmsDeg() << "°\n";
  ASSERT_GT(ok.n, 1500);  // 200 Hz, valid throughout
  EXPECT_LT(ok.rmsDeg(), 0.25);
  EXPECT_GT(ok.within_3_sigma, 0.95 * ok.n);
  EXPECT_GT(late.rmsDeg(), 3.0 * ok.rmsDeg());
}

}  // namespace
}  // namespace pcvpc::estimator
