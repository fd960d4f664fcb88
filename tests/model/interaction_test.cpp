// Classical homogeneous-coordinate image dynamics (x = X/Z, y = Y/Z, Z) against point kinematics,
// the rigid-body geometry oracle, and ViSP's vpFeaturePoint interaction matrix.

#include <gtest/gtest.h>

#include <visp3/core/vpMatrix.h>
#include <visp3/visual_features/vpFeaturePoint.h>
#include <cmath>
#include <cstdio>

#include "model_test_util.hpp"
#include "pcvpc/model/interaction.hpp"

namespace pcvpc::model {
namespace {

using test::randomVec;
using test::uniform;

Vec3 toHomogeneousState(const Vec3& P) { return Vec3(P.x() / P.z(), P.y() / P.z(), P.z()); }

/// Point kinematics in a camera moving with twist (v, ω) in C: Ṗ = -v - ω × P.
Vec3 pointRate(const Vec3& P, const Vec3& v, const Vec3& omega) { return -v - omega.cross(P); }

TEST(Interaction, RateMatchesDifferentiatedPointKinematics) {
  std::mt19937 rng(40);
  for (int i = 0; i < 100; ++i) {
    const Vec3 P(uniform(rng, -3, 3), uniform(rng, -2, 2), uniform(rng, 1, 10));
    const Vec3 v = randomVec(rng, -3, 3), omega = randomVec(rng, -2, 2);
    // d/dt (X/Z, Y/Z, Z) by the chain rule on the exact Ṗ.
    const Vec3 Pd = pointRate(P, v, omega);
    const Vec3 expected((Pd.x() * P.z() - P.x() * Pd.z()) / (P.z() * P.z()),
                        (Pd.y() * P.z() - P.y() * Pd.z()) / (P.z() * P.z()), Pd.z());
    EXPECT_LT((homogeneousFeatureRate(toHomogeneousState(P), v, omega) - expected).norm(), 1e-12);
  }
}

TEST(Interaction, ConstantTwistStepMatchesExactPointMotion) {
  // With a constant twist the point motion is a linear ODE; its fine-RK4 solution (1e-5 s steps,
  // error ~1e-17) is the oracle. homogeneousFeatureStep is RK4 at 1 ms: error O(dt⁴) ~ 1e-12.
  std::mt19937 rng(41);
  for (int trial = 0; trial < 5; ++trial) {
    Vec3 P(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, 4, 8));
    const Vec3 v = randomVec(rng, -1.5, 1.5), omega = randomVec(rng, -0.8, 0.8);
    Vec3 h = toHomogeneousState(P);
    for (int k = 0; k < 1000; ++k) {
      h = homogeneousFeatureStep(h, v, omega, 1e-3);
      for (int j = 0; j < 100; ++j) {
        const double dt = 1e-5;
        const Vec3 k1 = pointRate(P, v, omega), k2 = pointRate(P + 0.5 * dt * k1, v, omega),
                   k3 = pointRate(P + 0.5 * dt * k2, v, omega),
                   k4 = pointRate(P + dt * k3, v, omega);
        P += dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
      }
    }
    ASSERT_GT(P.z(), 0.5);
    EXPECT_LT((h - toHomogeneousState(P)).cwiseAbs().maxCoeff(), 1e-10);
  }
}

/// Flies the rigid-body oracle for 2 s and integrates the homogeneous feature with substeps of
/// dt_sub inside each 1 ms input hold, using the true camera twist at each substep's midpoint.
Vec3 homogeneousErrorAlongOracle(int substeps) {
  const CameraMount mount;
  const PcvpcModel model(mount);
  test::RigidBodyOracle truth(mount);
  const double dt = 1e-3, dt_sub = dt / substeps;
  Vec3 h = toHomogeneousState(truth.landmarkInCamera());
  for (int k = 0; k < 2000; ++k) {
    const Input u = truth.inputForStep(k * dt, dt);
    const Vec3 omega_b = u.tail<3>();
    for (int j = 0; j < substeps; ++j) {
      Vec3 p, v;
      Mat3 R;
      truth.propagate(u, (j + 0.5) * dt_sub, &p, &v, &R);
      Vec3 v_c, omega_c;
      model.cameraTwist(Quat(R), v, omega_b, &v_c, &omega_c);
      h = homogeneousFeatureStep(h, v_c, omega_c, dt_sub);
    }
    truth.advance(u, dt);
  }
  return (h - toHomogeneousState(truth.landmarkInCamera())).cwiseAbs();
}

TEST(Interaction, HomogeneousDynamicsMatchGeometryOracle) {
  // Unlike the bearing model, whose state carries v_w and q_wb, the homogeneous dynamics take the
  // camera twist as an input; v_c varies within each step (attitude and velocity change), and
  // holding its midpoint value is a second-order method. So the tolerance is the O(dt²) hold
  // error: the test shows the error is that (it falls ≈4× when the substep halves) and bounds it
  // at 1 ms by 2e-6 (x, y normalised; Z in m), ≈3e-7 measured on this flight.
  const Vec3 e1 = homogeneousErrorAlongOracle(1);
  const Vec3 e2 = homogeneousErrorAlongOracle(2);
  std::printf(
      "homogeneous vs geometry: dt 1 ms |e| = (%.3g, %.3g, %.3g), 0.5 ms (%.3g, %.3g, %.3g)\n",
      e1.x(), e1.y(), e1.z(), e2.x(), e2.y(), e2.z());
  EXPECT_LT(e1.maxCoeff(), 2e-6);
  const double ratio = e1.maxCoeff() / e2.maxCoeff();
  EXPECT_GT(ratio, 3.0);
  EXPECT_LT(ratio, 5.0);
}

TEST(Interaction, MatrixMatchesVispFeaturePoint) {
  // ViSP (visp3/visual_features/vpFeaturePoint): s = (x, y), ṡ = L v_c with v_c = (v, ω) the
  // camera's own velocity expressed in the camera frame (not the point's). We check the entries
  // and, independently, the convention by finite-differencing a static point seen from a camera
  // moving with twist (v, ω): P(δ) = exp(-[ω]δ)(P − v δ) to first order.
  std::mt19937 rng(42);
  const double pts[][3] = {
      {0.0, 0.0, 1.0}, {0.3, -0.2, 2.5}, {-0.8, 0.6, 7.0}, {1.1, 0.9, 0.8}, {-0.4, -1.2, 12.0}};
  for (const auto& pt : pts) {
    const double x = pt[0], y = pt[1], Z = pt[2];
    vpFeaturePoint fp;
    fp.buildFrom(x, y, Z);
    const vpMatrix Lv = fp.interaction();
    ASSERT_EQ(Lv.getRows(), 2u);
    ASSERT_EQ(Lv.getCols(), 6u);
    const Eigen::Matrix<double, 2, 6> L = pointInteractionMatrix(x, y, Z);
    for (int r = 0; r < 2; ++r) {
      for (int c = 0; c < 6; ++c) EXPECT_NEAR(L(r, c), Lv[r][c], 1e-14) << r << "," << c;
    }
    // Convention check: ViSP's L times a camera twist predicts the image motion of a static point.
    const Vec3 v = randomVec(rng, -1, 1), omega = randomVec(rng, -1, 1);
    vpColVector twist(6);
    for (int i = 0; i < 3; ++i) {
      twist[i] = v[i];
      twist[3 + i] = omega[i];
    }
    const vpColVector sdot = Lv * twist;
    const Vec3 P(x * Z, y * Z, Z);
    auto image_at = [&](double t) {
      // Camera pose after t: rotated by exp([ω] t), moved by v t (in the initial camera frame).
      const Mat3 R = quatExp(omega * t).toRotationMatrix();
      const Vec3 c = t * v;  // first order is enough for a central difference of the rate at 0
      const Vec3 Pt = R.transpose() * (P - c);
      return Vec2(Pt.x() / Pt.z(), Pt.y() / Pt.z());
    };
    const double h = 1e-6;
    const Vec2 fd = (image_at(h) - image_at(-h)) / (2 * h);
    EXPECT_NEAR(sdot[0], fd.x(), 1e-7);
    EXPECT_NEAR(sdot[1], fd.y(), 1e-7);
  }
}

}  // namespace
}  // namespace pcvpc::model
