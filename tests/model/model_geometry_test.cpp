// The PCVPC model (DESIGN §4, both corrections) against rigid-body geometry: bearing and distance
// computed from positions along a smooth non-planar flight must match the model integrated with
// step() at dt = 1 ms within 1e-6 rad and 1e-6 m after 2 s; the paper's printed orderings fail.

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>

#include "model_test_util.hpp"

namespace pcvpc::model {
namespace {

using test::AttitudeOrder;
using test::BearingOrder;
using test::RigidBodyOracle;

constexpr double kDt = 1e-3;
constexpr int kSteps = 2000;  // 2 s

double angleBetween(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

struct Errors {
  double bearing_end_rad = 0, distance_end_m = 0;  ///< after 2 s
  double bearing_max_rad = 0, distance_max_m = 0;  ///< over the whole flight
  double velocity_max = 0, attitude_max_rad = 0;
};

/// Flies the oracle for 2 s and integrates a model alongside with the same held inputs.
template <class StepFn>
Errors compareWithGeometry(const CameraMount& mount, const StepFn& step) {
  RigidBodyOracle truth(mount);
  State x = truth.modelState();
  Errors e;
  for (int k = 0; k < kSteps; ++k) {
    const Input u = truth.inputForStep(k * kDt, kDt);
    x = step(x, u, kDt);
    truth.advance(u, kDt);
    const StateView s = unpackState(x);
    const Vec3 p_c = truth.landmarkInCamera();
    e.bearing_end_rad = angleBetween(bearingOf(s.q_cl), p_c);
    e.distance_end_m = std::abs(s.d - p_c.norm());
    e.bearing_max_rad = std::max(e.bearing_max_rad, e.bearing_end_rad);
    e.distance_max_m = std::max(e.distance_max_m, e.distance_end_m);
    e.velocity_max = std::max(e.velocity_max, (s.v_w - truth.v()).norm());
    e.attitude_max_rad = std::max(e.attitude_max_rad, s.q_wb.angularDistance(Quat(truth.R())));
  }
  return e;
}

TEST(ModelGeometry, OracleFlightIsNonPlanarWithTimeVaryingRatesAndConsistentInputs) {
  // The test's premises: the flight leaves every plane, the body rates vary, the initial attitude
  // is far from identity, the landmark stays ahead, and the held flat inputs make the body follow
  // the flat path (so thrust really is along z_B and the rates match the attitude's derivative).
  RigidBodyOracle truth{CameraMount()};
  EXPECT_GT(Quat(truth.R()).angularDistance(Quat::Identity()), 0.5);
  Vec3 omega_min = Vec3::Constant(1e9), omega_max = Vec3::Constant(-1e9);
  Eigen::Matrix<double, 3, Eigen::Dynamic> path(3, kSteps);
  double min_depth = 1e9;
  for (int k = 0; k < kSteps; ++k) {
    const Input u = truth.inputForStep(k * kDt, kDt);
    omega_min = omega_min.cwiseMin(u.tail<3>());
    omega_max = omega_max.cwiseMax(u.tail<3>());
    truth.advance(u, kDt);
    path.col(k) = truth.p();
    min_depth = std::min(min_depth, truth.landmarkInCamera().z());
  }
  EXPECT_GT((omega_max - omega_min).minCoeff(), 0.3) << "body rates must vary on every axis";
  const Vec3 mean = path.rowwise().mean();
  const Eigen::Matrix3d scatter = (path.colwise() - mean) * (path.colwise() - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(scatter / kSteps);
  EXPECT_GT(std::sqrt(es.eigenvalues()[0]), 0.05) << "path must be non-planar";
  EXPECT_GT(min_depth, 2.0) << "landmark must stay in front of the camera";
  const double T = kSteps * kDt;
  EXPECT_LT((truth.p() - truth.position(T)).norm(), 1e-5);
  EXPECT_LT((truth.v() - truth.velocity(T)).norm(), 1e-5);
  EXPECT_LT(Quat(truth.R()).angularDistance(Quat(truth.attitude(T))), 1e-5);
}

TEST(ModelGeometry, BearingAndDistanceMatchPositionsAfterTwoSeconds) {
  CameraMount tilted;
  tilted.q_bc = (Quat(Eigen::AngleAxisd(0.3, Vec3::UnitY())) * tilted.q_bc).normalized();
  tilted.p_cb_b = Vec3(0.15, -0.04, 0.07);
  for (const CameraMount& mount : {CameraMount(), tilted}) {
    const PcvpcModel model(mount);
    const Errors e = compareWithGeometry(
        mount, [&](const State& x, const Input& u, double dt) { return model.step(x, u, dt); });
    std::printf(
        "model vs geometry: bearing %.3g rad (max %.3g), distance %.3g m (max %.3g), "
        "velocity %.3g m/s, attitude %.3g rad\n",
        e.bearing_end_rad, e.bearing_max_rad, e.distance_end_m, e.distance_max_m, e.velocity_max,
        e.attitude_max_rad);
    EXPECT_LT(e.bearing_end_rad, 1e-6);
    EXPECT_LT(e.distance_end_m, 1e-6);
    EXPECT_LT(e.bearing_max_rad, 1e-6);
    EXPECT_LT(e.distance_max_m, 1e-6);
    EXPECT_LT(e.velocity_max, 1e-6);
    EXPECT_LT(e.attitude_max_rad, 1e-6);
  }
}

TEST(ModelGeometry, ContinuousFlatPathMatchesWithinTheInputHoldError) {
  // Second oracle with no zero-order hold in the truth: the analytic flat path itself (continuous
  // c(t), ω_b(t)). The model holds the midpoint input over each 1 ms step, a second-order
  // approximation of the time-varying input, so its error here is O(dt²) — still within 1e-6.
  const CameraMount mount;
  const PcvpcModel model(mount);
  const RigidBodyOracle path(mount);
  auto camera_point = [&](double t) {
    return path.landmarkInCamera(path.position(t), path.attitude(t));
  };
  const Vec3 p_c0 = camera_point(0.0);
  State x = packState(path.velocity(0.0), Quat(path.attitude(0.0)), bearingQuatFromVector(p_c0),
                      p_c0.norm());
  for (int k = 0; k < kSteps; ++k) x = model.step(x, path.inputForStep(k * kDt, kDt), kDt);
  const StateView s = unpackState(x);
  const Vec3 p_c = camera_point(kSteps * kDt);
  const double e_n = angleBetween(bearingOf(s.q_cl), p_c), e_d = std::abs(s.d - p_c.norm());
  std::printf("model vs continuous flat path: bearing %.3g rad, distance %.3g m\n", e_n, e_d);
  EXPECT_LT(e_n, 1e-6);
  EXPECT_LT(e_d, 1e-6);
}

Errors referenceVariant(AttitudeOrder att, BearingOrder brg) {
  const CameraMount mount;
  return compareWithGeometry(mount, [&](const State& x, const Input& u, double dt) {
    return test::referenceStep(mount, kGravity, x, u, dt, att, brg);
  });
}

TEST(ModelGeometry, ReadableReferenceWithBothCorrectionsAlsoMatches) {
  // Sanity check of the variant machinery below: with both corrections it passes.
  const Errors e = referenceVariant(AttitudeOrder::kBodyRateRight, BearingOrder::kCameraRateLeft);
  EXPECT_LT(e.bearing_end_rad, 1e-6);
  EXPECT_LT(e.distance_end_m, 1e-6);
}

TEST(ModelGeometry, PaperPrintedAttitudeOrderingFails) {
  // Paper eq. (4) as printed: q̇_wb = ½ (0, ω_b) ⊗ q_wb (a world-frame rate fed body rates).
  const Errors e = referenceVariant(AttitudeOrder::kPrintedLeft, BearingOrder::kCameraRateLeft);
  std::printf("printed attitude ordering: bearing %.3g rad, distance %.3g m, attitude %.3g rad\n",
              e.bearing_end_rad, e.distance_end_m, e.attitude_max_rad);
  EXPECT_GT(e.bearing_end_rad, 1e-3);
  EXPECT_GT(e.distance_end_m, 1e-3);
}

TEST(ModelGeometry, CameraRateMultipliedOnTheRightFails) {
  // The C-frame rate w⊥ applied on the right, q̇_cl = ½ q_cl ⊗ (0, w⊥): a landmark-frame rate.
  const Errors e = referenceVariant(AttitudeOrder::kBodyRateRight, BearingOrder::kCameraRateRight);
  std::printf("bearing rate on the right: bearing %.3g rad, distance %.3g m\n", e.bearing_end_rad,
              e.distance_end_m);
  EXPECT_GT(e.bearing_end_rad, 1e-3);
  EXPECT_GT(e.distance_end_m, 1e-3);
}

TEST(ModelGeometry, BothPrintedOrderingsTogetherFail) {
  const Errors e = referenceVariant(AttitudeOrder::kPrintedLeft, BearingOrder::kCameraRateRight);
  EXPECT_GT(e.bearing_end_rad, 1e-3);
}

TEST(ModelGeometry, PrintedTwoVectorReadAsLandmarkFrameRateIsEquivalent) {
  // The printed 2-vector ½ Nᵀ w is the x-y rate of the L frame: q_cl ⊗ (0, Nᵀw, 0) equals
  // (0, w⊥) ⊗ q_cl because q_cl⁻¹ ⊙ w⊥ = (Nᵀ w, 0). Correction (b) is about using it as a
  // 4-vector rate, not about the formula's content.
  const Errors e = referenceVariant(AttitudeOrder::kBodyRateRight, BearingOrder::kPrintedTangent2);
  EXPECT_LT(e.bearing_end_rad, 1e-6);
  EXPECT_LT(e.distance_end_m, 1e-6);
}

}  // namespace
}  // namespace pcvpc::model
