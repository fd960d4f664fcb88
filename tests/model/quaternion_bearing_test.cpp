// Quaternion and bearing-vector identities (paper §II-B), checked against Eigen's own quaternion
// algebra, finite differences and elementary geometry.

#include <gtest/gtest.h>

#include <cmath>

#include "model_test_util.hpp"
#include "pcvpc/model/bearing.hpp"
#include "pcvpc/model/pcvpc_model.hpp"
#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::model {
namespace {

using test::randomUnitQuat;
using test::randomVec;
using test::uniform;

Quat randomQuat(std::mt19937& rng) {  // not unit: the product matrices are bilinear
  return Quat(uniform(rng, -2, 2), uniform(rng, -2, 2), uniform(rng, -2, 2), uniform(rng, -2, 2));
}

TEST(Quaternion, WxyzStorageRoundTripsAndIsNotEigenCoeffOrder) {
  const Quat q(0.1, 0.2, 0.3, 0.4);
  const Vec4 s = toWxyz(q);
  EXPECT_EQ(s, Vec4(0.1, 0.2, 0.3, 0.4));
  EXPECT_EQ(q.coeffs(), Vec4(0.2, 0.3, 0.4, 0.1));  // Eigen stores (x, y, z, w)
  EXPECT_EQ(fromWxyz(s).coeffs(), q.coeffs());
  double raw[4];
  toWxyz(q, raw);
  EXPECT_EQ(fromWxyz(raw).coeffs(), q.coeffs());
}

// Tilt against the construction: a rotation by θ about any horizontal axis, then any heading,
// tilts the thrust axis by θ; heading alone tilts nothing; scale does not matter.
TEST(Quaternion, TiltIsTheAngleAboutAHorizontalAxisWhateverTheHeading) {
  for (const double theta_deg : {0.0, 12.5, 45.0, 90.0, 135.0, 180.0}) {
    for (const double axis_deg : {0.0, 30.0, 200.0}) {
      for (const double yaw_deg : {-170.0, 0.0, 65.0}) {
        const double a = axis_deg * M_PI / 180.0;
        const Quat q = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Vec3::UnitZ()) *
                       Eigen::AngleAxisd(theta_deg * M_PI / 180.0,
                                         Vec3(std::cos(a), std::sin(a), 0.0));
        EXPECT_NEAR(tiltDeg(q), theta_deg, 1e-6) << theta_deg << " " << axis_deg << " " << yaw_deg;
        EXPECT_NEAR(tiltDeg(Quat(2.0 * q.coeffs())), theta_deg, 1e-6);
      }
    }
  }
}

TEST(Quaternion, LeftAndRightMatricesReproduceEigenHamiltonProducts) {
  std::mt19937 rng(10);
  for (int i = 0; i < 100; ++i) {
    const Quat p = randomQuat(rng), q = randomQuat(rng);
    const Vec4 pq = toWxyz(p * q);
    EXPECT_LT((quatLeft(p) * toWxyz(q) - pq).norm(), 1e-13);
    EXPECT_LT((quatRight(q) * toWxyz(p) - pq).norm(), 1e-13);
  }
  // Hamilton convention: i ⊗ j = k.
  EXPECT_LT((toWxyz(Quat(0, 1, 0, 0) * Quat(0, 0, 1, 0)) - Vec4(0, 0, 0, 1)).norm(), 1e-15);
}

TEST(Quaternion, HomogeneousRotationIsQVQConjugate) {
  std::mt19937 rng(11);
  for (int i = 0; i < 100; ++i) {
    const Quat q = randomQuat(rng);
    const Vec3 v = randomVec(rng, -3, 3);
    const Quat qvq = q * Quat(0, v.x(), v.y(), v.z()) * q.conjugate();
    EXPECT_LT((rotationHomogeneous(toWxyz(q)) * v - qvq.vec()).norm(), 1e-12);
    const Quat u = q.normalized();
    EXPECT_LT((rotationHomogeneous(toWxyz(u)) - u.toRotationMatrix()).norm(), 1e-14);
  }
}

TEST(Quaternion, RotateJacobianMatchesCentralDifferences) {
  std::mt19937 rng(12);
  for (int i = 0; i < 50; ++i) {
    const Vec4 q = toWxyz(randomQuat(rng));
    const Vec3 v = randomVec(rng, -3, 3);
    const Eigen::Matrix<double, 3, 4> fd = test::centralDifference<3, 4>(
        [&](const Vec4& y) { return Vec3(rotationHomogeneous(y) * v); }, q, 1e-6);
    EXPECT_LT(test::relativeError(rotateJacobian(q, v), fd), 1e-8);
  }
}

TEST(Quaternion, ExpLogRoundTrip) {
  std::mt19937 rng(13);
  for (int i = 0; i < 200; ++i) {
    Vec3 axis = randomVec(rng, -1, 1).normalized();
    const double angle = uniform(rng, 0.0, M_PI - 1e-6);
    const Vec3 theta = angle * axis;
    const Quat q = quatExp(theta);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    EXPECT_LT((quatLog(q) - theta).norm(), 1e-9);
    // Agrees with Eigen's angle-axis.
    EXPECT_LT(q.angularDistance(Quat(Eigen::AngleAxisd(angle, axis))), 1e-12);
    // exp(log(q)) = q up to sign, also for the negated quaternion (log is sign-safe).
    const Quat neg(-q.w(), -q.x(), -q.y(), -q.z());
    EXPECT_LT((quatLog(neg) - theta).norm(), 1e-9);
  }
  EXPECT_LT(quatLog(Quat::Identity()).norm(), 1e-15);
  EXPECT_LT((quatExp(Vec3(1e-14, 0, 0)).vec() - Vec3(5e-15, 0, 0)).norm(), 1e-20);
}

TEST(Quaternion, ErrorVectorIsSignSafeAndSmallAngleEqualsRotationVector) {
  std::mt19937 rng(14);
  for (int i = 0; i < 100; ++i) {
    const Quat ref = randomUnitQuat(rng);
    const Vec3 delta = randomVec(rng, -1e-4, 1e-4);
    const Quat q = ref * quatExp(delta);  // perturbation in the frame of ref
    const Quat neg_q(-q.w(), -q.x(), -q.y(), -q.z());
    EXPECT_LT((quatErrorVector(q, ref) - delta).norm(), 1e-11);
    EXPECT_LT((quatErrorVector(neg_q, ref) - delta).norm(), 1e-11);
    const Quat other = randomUnitQuat(rng);
    const Quat neg_other(-other.w(), -other.x(), -other.y(), -other.z());
    EXPECT_LT((quatErrorVector(other, ref) - quatErrorVector(neg_other, ref)).norm(), 1e-14);
  }
}

TEST(Quaternion, EulerZyxRoundTripAndYaw) {
  std::mt19937 rng(15);
  for (int i = 0; i < 100; ++i) {
    const double roll = uniform(rng, -3.0, 3.0), pitch = uniform(rng, -1.5, 1.5),
                 yaw = uniform(rng, -3.1, 3.1);
    const Quat q = fromEulerZyx(roll, pitch, yaw);
    const Vec3 e = eulerZyxOf(q);
    EXPECT_NEAR(e.x(), roll, 1e-9);
    EXPECT_NEAR(e.y(), pitch, 1e-9);
    EXPECT_NEAR(e.z(), yaw, 1e-9);
    EXPECT_NEAR(yawOf(q), yaw, 1e-9);
    // Yaw is the heading of the body x axis projected on the horizontal plane.
    const Vec3 x_w = q * Vec3::UnitX();
    EXPECT_NEAR(std::atan2(x_w.y(), x_w.x()), yaw, 1e-9);
  }
}

TEST(Bearing, AngleAxisBetweenRotatesBOntoA) {
  std::mt19937 rng(20);
  for (int i = 0; i < 200; ++i) {
    const Vec3 a = randomVec(rng, -1, 1).normalized(), b = randomVec(rng, -1, 1).normalized();
    const Vec3 theta = angleAxisBetween(a, b);
    EXPECT_LT((quatExp(theta) * b - a).norm(), 1e-12);
    EXPECT_NEAR(theta.norm(), std::acos(std::clamp(a.dot(b), -1.0, 1.0)), 1e-7);  // arccos(bᵀa)
    EXPECT_NEAR(theta.dot(a), 0.0, 1e-12);  // minimal rotation: axis ⟂ a and b
    EXPECT_NEAR(theta.dot(b), 0.0, 1e-12);
  }
  const Vec3 a(0, 0.6, 0.8);
  EXPECT_LT(angleAxisBetween(a, a).norm(), 1e-15);
  const Vec3 anti = angleAxisBetween(-a, a);
  EXPECT_NEAR(anti.norm(), M_PI, 1e-12);
  EXPECT_LT((quatExp(anti) * a + a).norm(), 1e-12);
}

TEST(Bearing, QuatFromVectorMapsEzOntoTheUnitVector) {
  std::mt19937 rng(21);
  for (int i = 0; i < 200; ++i) {
    const Vec3 p = randomVec(rng, -10, 10);
    const Quat q = bearingQuatFromVector(p);
    EXPECT_NEAR(q.norm(), 1.0, 1e-14);
    EXPECT_LT((bearingOf(q) - p.normalized()).norm(), 1e-12);
    EXPECT_LT((q * Vec3::UnitZ() - p.normalized()).norm(), 1e-12);
  }
}

TEST(Bearing, TangentBasisIsOrthonormalAndPerpendicularToN) {
  std::mt19937 rng(22);
  for (int i = 0; i < 200; ++i) {
    const Quat q = randomUnitQuat(rng);
    const Eigen::Matrix<double, 3, 2> N = tangentBasisOf(q);
    const Vec3 n = bearingOf(q);
    EXPECT_LT((N.transpose() * N - Eigen::Matrix2d::Identity()).norm(), 1e-14);
    EXPECT_LT((N.transpose() * n).norm(), 1e-14);
    // N Nᵀ is the projection onto the tangent plane (the w⊥ of the model).
    EXPECT_LT((N * N.transpose() - (Mat3::Identity() - n * n.transpose())).norm(), 1e-14);
    // Right-handed: N0 × N1 = n.
    EXPECT_LT((N.col(0).cross(N.col(1)) - n).norm(), 1e-14);
  }
}

TEST(Bearing, ImageCoordinatesRoundTrip) {
  std::mt19937 rng(23);
  for (int i = 0; i < 200; ++i) {
    // s -> q_cl -> s, over a field of view wider than the camera's.
    const Vec2 s(uniform(rng, -2.0, 2.0), uniform(rng, -2.0, 2.0));
    const Quat q = bearingQuatFromImage(s);
    EXPECT_LT((homogeneous(bearingOf(q)) - s).norm(), 1e-12);
    // n -> s -> q_cl -> n for forward bearings.
    Vec3 n = randomVec(rng, -1, 1);
    n.z() = std::abs(n.z()) + 0.2;
    n.normalize();
    EXPECT_LT((bearingOf(bearingQuatFromImage(homogeneous(n))) - n).norm(), 1e-12);
    // eq. (3): p = s z = n d.
    const double d = uniform(rng, 1, 10);
    const Vec3 p = n * d;
    const Vec2 sp = homogeneous(p);
    EXPECT_LT((Vec3(sp.x(), sp.y(), 1.0) * p.z() - p).norm(), 1e-12);
  }
}

TEST(Bearing, HomogeneousJacobianMatchesCentralDifferences) {
  std::mt19937 rng(24);
  for (int i = 0; i < 50; ++i) {
    Vec3 p = randomVec(rng, -3, 3);
    p.z() = uniform(rng, 0.5, 5);
    const Eigen::Matrix<double, 2, 3> fd =
        test::centralDifference<2, 3>([](const Vec3& y) { return Vec2(homogeneous(y)); }, p, 1e-6);
    EXPECT_LT(test::relativeError(homogeneousJacobian(p), fd), 1e-8);
  }
}

TEST(PcvpcModel, CompensatedImageIsTheViewOfALevelVirtualCamera) {
  // eq. (9): the landmark direction in W, seen from a camera on a body with identity attitude.
  std::mt19937 rng(25);
  const PcvpcModel model;
  const Quat q_bc = model.mount().q_bc;
  for (int i = 0; i < 100; ++i) {
    const Quat q_wb = randomUnitQuat(rng);
    const Quat q_cl =
        bearingQuatFromVector(Vec3(uniform(rng, -0.5, 0.5), uniform(rng, -0.5, 0.5), 1));
    const Vec3 dir_w = q_wb.toRotationMatrix() * q_bc.toRotationMatrix() * bearingOf(q_cl);
    const Vec3 dir_virtual = q_bc.toRotationMatrix().transpose() * dir_w;
    if (dir_virtual.z() < 0.1) continue;
    EXPECT_LT((model.compensatedImage(q_wb, q_cl) - homogeneous(dir_virtual)).norm(), 1e-11);
  }
  // Identity attitude: the compensated image is the image.
  const Quat q_cl = bearingQuatFromImage(Vec2(0.2, -0.1));
  EXPECT_LT((model.compensatedImage(Quat::Identity(), q_cl) - Vec2(0.2, -0.1)).norm(), 1e-14);
}

TEST(PcvpcModel, CameraTwistIsTheVelocityOfTheCameraCentre) {
  // Body moving with constant v_w and body rates: camera centre p + R(t) p_cb_b, R(t) = R0 exp(ω
  // t).
  std::mt19937 rng(26);
  const PcvpcModel model;
  const Mat3 R_bc = model.mount().q_bc.toRotationMatrix();
  for (int i = 0; i < 20; ++i) {
    const Quat q0 = randomUnitQuat(rng);
    const Vec3 v_w = randomVec(rng, -5, 5), omega_b = randomVec(rng, -3, 3);
    auto R = [&](double t) {
      return Mat3(q0.toRotationMatrix() * quatExp(omega_b * t).toRotationMatrix());
    };
    auto centre = [&](double t) { return Vec3(v_w * t + R(t) * model.mount().p_cb_b); };
    const double h = 1e-5;
    const Vec3 v_cam_w = (centre(h) - centre(-h)) / (2 * h);
    const Mat3 Rdot = (R(h) - R(-h)) / (2 * h);
    const Mat3 Omega_c = (R(0) * R_bc).transpose() * Rdot * R_bc;  // [ω_c]×
    Vec3 v_c, omega_c;
    model.cameraTwist(q0, v_w, omega_b, &v_c, &omega_c);
    EXPECT_LT((v_c - (R(0) * R_bc).transpose() * v_cam_w).norm(), 1e-8);
    EXPECT_LT((omega_c - Vec3(Omega_c(2, 1), Omega_c(0, 2), Omega_c(1, 0))).norm(), 1e-8);
  }
}

}  // namespace
}  // namespace pcvpc::model
