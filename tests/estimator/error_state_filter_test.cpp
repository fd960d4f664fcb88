// The filter's mathematics against independent oracles: finite differences of the nonlinear
// propagation and measurement functions, and the landmark geometry of a known camera path.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "pcvpc/estimator/error_state_filter.hpp"
#include "pcvpc/model/bearing.hpp"
#include "synthetic_flight.hpp"

namespace pcvpc::estimator {
namespace {

using testing::FlatTrajectory;
using testing::SensorConfig;
using testing::Truth;

/// A generic moving state with a feature, off every axis.
NominalState genericState() {
  NominalState x;
  x.v_w = Vec3(2.1, -1.3, 0.7);
  x.q_wb = model::fromEulerZyx(0.3, -0.25, 0.8);
  x.gyro_bias = Vec3(0.01, -0.02, 0.015);
  x.accel_bias = Vec3(0.1, -0.05, 0.2);
  x.q_cl = model::bearingQuatFromVector(Vec3(0.3, -0.2, 1.0));
  x.d = 4.5;
  x.has_feature = true;
  return x;
}

const Vec3 kGyro(0.9, -1.4, 0.6);
const Vec3 kAccel(1.5, -0.8, 11.0);

TEST(ErrorStateFilter, ErrorDynamicsMatchFiniteDifferencesOfTheNominalPropagation) {
  const EstimatorParams params;
  const ErrorStateFilter filter(params);
  const NominalState x = genericState();
  ErrorCovariance F;
  NoiseJacobian G;
  filter.errorDynamics(x, kGyro, kAccel, &F, &G);

  // Φ_fd(:, i) = [prop(x ⊞ ε eᵢ) ⊟ prop(x) − prop(x ⊞ −ε eᵢ) ⊟ prop(x)] / 2ε, and F ≈ (Φ − I)/dt.
  const double dt = 1e-4, eps = 1e-6;
  const NominalState x1 = filter.propagateNominal(x, kGyro, kAccel, dt);
  for (int i = 0; i < kNe; ++i) {
    ErrorVector e = ErrorVector::Zero();
    e[i] = eps;
    const ErrorVector dp = ErrorStateFilter::boxMinus(
        filter.propagateNominal(ErrorStateFilter::boxPlus(x, e), kGyro, kAccel, dt), x1);
    const ErrorVector dm = ErrorStateFilter::boxMinus(
        filter.propagateNominal(ErrorStateFilter::boxPlus(x, -e), kGyro, kAccel, dt), x1);
    ErrorVector col = (dp - dm) / (2 * eps);
    col[i] -= 1.0;
    col /= dt;
    for (int r = 0; r < kNe; ++r) {
      EXPECT_NEAR(col[r], F(r, i), 2e-3 * std::max(1.0, std::abs(F(r, i))))
          << "F(" << r << "," << i << ")";
    }
  }
  // Noise Jacobian: n_g and n_a enter like measured gyro/accel perturbations of −n.
  for (int i = 0; i < 6; ++i) {
    Vec3 dg = Vec3::Zero(), da = Vec3::Zero();
    (i < 3 ? dg : da)[i % 3] = eps;
    const ErrorVector dp =
        ErrorStateFilter::boxMinus(filter.propagateNominal(x, kGyro - dg, kAccel - da, dt), x1);
    const ErrorVector dm =
        ErrorStateFilter::boxMinus(filter.propagateNominal(x, kGyro + dg, kAccel + da, dt), x1);
    const ErrorVector col = (dp - dm) / (2 * eps) / dt;
    for (int r = 0; r < kNe; ++r) {
      EXPECT_NEAR(col[r], G(r, i), 2e-3 * std::max(1.0, std::abs(G(r, i))))
          << "G(" << r << "," << i << ")";
    }
  }
}

TEST(ErrorStateFilter, MeasurementJacobiansMatchFiniteDifferences) {
  const ErrorStateFilter filter{EstimatorParams{}};
  const NominalState x = genericState();
  const auto Hv = filter.velocityJacobian(x);
  const auto Hh = filter.headingJacobian(x);
  const double eps = 1e-6;
  for (int i = 0; i < kNe; ++i) {
    ErrorVector e = ErrorVector::Zero();
    e[i] = eps;
    const NominalState xp = ErrorStateFilter::boxPlus(x, e), xm = ErrorStateFilter::boxPlus(x, -e);
    const Vec3 dv = (xp.q_wb.conjugate() * xp.v_w - xm.q_wb.conjugate() * xm.v_w) / (2 * eps);
    for (int r = 0; r < 3; ++r) EXPECT_NEAR(dv[r], Hv(r, i), 1e-7) << "Hv(" << r << "," << i << ")";
    const double dyaw = (model::yawOf(xp.q_wb) - model::yawOf(xm.q_wb)) / (2 * eps);
    EXPECT_NEAR(dyaw, Hh(0, i), 1e-7) << "Hh(0," << i << ")";
  }
}

TEST(ErrorStateFilter, BoxPlusAndBoxMinusAreInverse) {
  const NominalState x = genericState();
  ErrorVector e;
  e << 0.1, -0.2, 0.05, 0.02, -0.03, 0.04, 1e-3, -2e-3, 3e-3, 0.01, 0.02, -0.03, 0.01, -0.02, 0.3;
  const ErrorVector back = ErrorStateFilter::boxMinus(ErrorStateFilter::boxPlus(x, e), x);
  EXPECT_LT((back - e).norm(), 1e-9);
}

TEST(ErrorStateFilter, FeaturePropagationFollowsTheLandmarkGeometry) {
  // Noise-free IMU from the flat trajectory; the nominal feature must track the bearing and
  // distance computed from positions (DESIGN §4: a camera moving along a known path).
  const FlatTrajectory traj(testing::aggressiveSpec());
  SensorConfig cfg;
  const ErrorStateFilter filter{EstimatorParams{}};
  const double t0 = 3.0, dt = 0.005;
  Truth x0 = traj.at(t0);
  NominalState s;
  s.v_w = x0.v_w;
  s.q_wb = x0.q_wb;
  Vec3 n;
  double d;
  testing::landmarkInCamera(x0, cfg, &n, &d);
  s.q_cl = model::bearingQuatFromVector(n);
  s.d = d;
  s.has_feature = true;
  double max_bearing = 0, max_dist = 0;
  for (int k = 0; k < 400; ++k) {  // 2 s
    const Truth xm = traj.at(t0 + (k + 0.5) * dt);
    s = filter.propagateNominal(s, xm.omega_b, xm.f_b, dt);
    const Truth x = traj.at(t0 + (k + 1) * dt);
    testing::landmarkInCamera(x, cfg, &n, &d);
    const Vec3 n_hat = model::bearingOf(s.q_cl);
    max_bearing = std::max(max_bearing, std::atan2(n_hat.cross(n).norm(), n_hat.dot(n)));
    max_dist = std::max(max_dist, std::abs(s.d - d));
  }
  EXPECT_LT(max_bearing, 2e-4);  // rad, over 2 s of open-loop integration at 200 Hz
  EXPECT_LT(max_dist, 2e-3);     // m
  // And it does move: the bearing changes by far more than the tolerance over the segment.
  Vec3 n0;
  testing::landmarkInCamera(x0, cfg, &n0, &d);
  EXPECT_GT(std::acos(std::clamp(n0.dot(n), -1.0, 1.0)), 0.05);
}

TEST(ErrorStateFilter, UpdatesKeepTheCovarianceSymmetricPositiveDefiniteAndShrinkIt) {
  const ErrorStateFilter filter{EstimatorParams{}};
  FilterState s;
  s.x = genericState();
  s.P = filter.initialCovariance();
  s.P.block<3, 3>(kEbeta, kEbeta) = 1e-4 * Eigen::Matrix3d::Identity();
  for (int k = 0; k < 50; ++k) filter.propagate(s, kGyro, kAccel, 0.005);
  const ErrorCovariance P0 = s.P;
  // Measurements equal to the predictions: the state does not move (no reset Jacobian), so the
  // covariance must shrink by exactly the information added.
  ASSERT_EQ(filter.updateVelocity(s, s.x.q_wb.conjugate() * s.x.v_w, 0.05, false).outcome,
            UpdateOutcome::kFused);
  ASSERT_EQ(filter.updateHeading(s, model::yawOf(s.x.q_wb), 0.02, false).outcome,
            UpdateOutcome::kFused);
  ASSERT_EQ(filter.updateTag(s, s.x.q_cl, s.x.d, false).outcome, UpdateOutcome::kFused);
  EXPECT_LT((s.P - s.P.transpose()).norm(), 1e-15);
  const Eigen::SelfAdjointEigenSolver<ErrorCovariance> eig(s.P);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  // Information only adds: P0 − P is positive semi-definite.
  const Eigen::SelfAdjointEigenSolver<ErrorCovariance> diff(P0 - s.P);
  EXPECT_GT(diff.eigenvalues().minCoeff(), -1e-12);
  EXPECT_LT(s.P(kEv, kEv), P0(kEv, kEv));
  EXPECT_LT(s.P(kEtheta + 2, kEtheta + 2), P0(kEtheta + 2, kEtheta + 2));
  EXPECT_LT(s.P(kEd, kEd), P0(kEd, kEd));
  // A measurement that moves the state keeps P symmetric positive definite as well.
  ASSERT_EQ(filter.updateHeading(s, model::yawOf(s.x.q_wb) + 0.1, 0.02, false).outcome,
            UpdateOutcome::kFused);
  ASSERT_EQ(filter.updateVelocity(s, Vec3(1.0, 2.0, -0.5), 0.05, false).outcome,
            UpdateOutcome::kFused);
  EXPECT_LT((s.P - s.P.transpose()).norm(), 1e-15);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<ErrorCovariance>(s.P).eigenvalues().minCoeff(), 0.0);
}

TEST(ErrorStateFilter, SchmidtTagUpdateLeavesTheNavigationStatesAlone) {
  EstimatorParams p;
  p.tag_corrects_navigation = false;
  const ErrorStateFilter schmidt(p);
  const ErrorStateFilter joint{EstimatorParams{}};
  FilterState s;
  s.x = genericState();
  s.P = joint.initialCovariance();
  s.P.block<3, 3>(kEbeta, kEbeta) = 1e-4 * Eigen::Matrix3d::Identity();
  for (int k = 0; k < 50; ++k) joint.propagate(s, kGyro, kAccel, 0.005);  // builds cross terms
  const Quat q_meas = model::bearingQuatFromVector(Vec3(0.32, -0.21, 1.0));
  FilterState a = s, b = s;
  schmidt.updateTag(a, q_meas, 4.3, false);
  joint.updateTag(b, q_meas, 4.3, false);
  EXPECT_EQ((a.x.v_w - s.x.v_w).norm(), 0.0);
  EXPECT_EQ(a.x.q_wb.angularDistance(s.x.q_wb), 0.0);
  EXPECT_GT((b.x.v_w - s.x.v_w).norm(), 1e-6);  // the joint update does use the cross terms
  EXPECT_GT(model::bearingOf(a.x.q_cl).dot(model::bearingOf(q_meas)),
            model::bearingOf(s.x.q_cl).dot(model::bearingOf(q_meas)));
  const Eigen::SelfAdjointEigenSolver<ErrorCovariance> eig(a.P);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
}

TEST(ErrorStateFilter, TwentyDegreeBearingOutlierIsGated) {
  const ErrorStateFilter filter{EstimatorParams{}};
  FilterState s;
  s.x = genericState();
  s.P = filter.initialCovariance();
  filter.initialiseFeature(s, s.x.q_cl, s.x.d);
  const Vec3 axis = model::tangentBasisOf(s.x.q_cl).col(0);
  const Quat outlier = model::quatExp(20.0 * M_PI / 180.0 * axis) * s.x.q_cl;
  const FilterState before = s;
  const UpdateResult r = filter.updateTag(s, outlier, s.x.d, true);
  EXPECT_EQ(r.outcome, UpdateOutcome::kGated);
  EXPECT_GT(r.mahalanobis2, 1e3);
  EXPECT_EQ(s.x.q_cl.coeffs(), before.x.q_cl.coeffs());
  EXPECT_EQ(s.P, before.P);
  // The same 0.2° away is fused.
  const Quat inlier = model::quatExp(0.2 * M_PI / 180.0 * axis) * s.x.q_cl;
  EXPECT_EQ(filter.updateTag(s, inlier, s.x.d, true).outcome, UpdateOutcome::kFused);
}

}  // namespace
}  // namespace pcvpc::estimator
