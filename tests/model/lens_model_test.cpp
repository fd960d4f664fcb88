// The camera model's lenses — rational polynomial and equidistant fisheye — against OpenCV's
// cv::projectPoints (8 coefficients) and cv::fisheye::projectPoints, their Jacobians against
// OpenCV's and finite differences, unprojection round trips (a fisheye beyond 180° included), and
// the FOV bound clamped to a lens (model::lensFovBound) checked by projecting its rectangle through
// OpenCV into the image.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <vector>

#include "model_test_util.hpp"
#include "pcvpc/model/camera.hpp"
#include "pcvpc/model/fov_bound.hpp"
#include "pcvpc/params/params.hpp"

namespace pcvpc::model {
namespace {

using test::uniform;

/// Equidistant lens whose image corner (400 px from the centre at 640×480) is `half_diag_deg` off
/// the axis with k = 0 (θ_d = θ: r = f θ).
CameraIntrinsics fisheye(double half_diag_deg, const std::array<double, 4>& k = {0, 0, 0, 0}) {
  CameraIntrinsics c;
  c.fx_px = c.fy_px = 400.0 / (half_diag_deg * M_PI / 180.0);
  return withLens(c, LensModel::kEquidistant, {k[0], k[1], k[2], k[3], 0, 0, 0, 0});
}

/// A rational lens monotonic out beyond its image corners (r_d(r) increasing to r = 3).
CameraIntrinsics rational() {
  CameraIntrinsics c;
  c.fx_px = 270.2;
  c.fy_px = 268.1;
  c.cx_px = 321.3;
  c.cy_px = 238.4;
  return withLens(c, LensModel::kRationalPolynomial,
                  {-0.1, 0.01, 1e-3, -5e-4, 1e-3, 0.02, -0.003, 5e-4});
}

/// The flights' barrel lens: plumb-bob k1 = −0.3, k2 = 0.1 at the default intrinsics.
CameraIntrinsics barrel() {
  CameraIntrinsics c;
  c.distortion = {-0.3, 0.1, 0, 0, 0};
  return c;
}

cv::Matx33d matrixOf(const CameraIntrinsics& k) {
  return cv::Matx33d(k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1);
}

/// OpenCV's projection of p_c (any lens), and d(px)/d(p_c) from its tvec Jacobian (rvec = 0).
Vec2 openCvProject(const CameraIntrinsics& k, const Vec3& p, Eigen::Matrix<double, 2, 3>* J) {
  const std::array<double, 8> c = lensCoefficients(k);
  std::vector<cv::Point3d> obj{cv::Point3d(p.x(), p.y(), p.z())};
  std::vector<cv::Point2d> img;
  cv::Mat jac;
  const cv::Vec3d zero(0, 0, 0);
  if (lensModelOf(k) == LensModel::kEquidistant) {
    cv::fisheye::projectPoints(obj, img, zero, zero, matrixOf(k),
                               cv::Vec4d(c[0], c[1], c[2], c[3]), 0.0, jac);
    // fisheye jacobian columns: 2 f, 2 c, 4 k, 3 rvec, 3 tvec, 1 alpha.
    if (J) {
      for (int r = 0; r < 2; ++r)
        for (int j = 0; j < 3; ++j) (*J)(r, j) = jac.at<double>(r, 11 + j);
    }
  } else {
    cv::projectPoints(obj, zero, zero, matrixOf(k), cv::Matx<double, 1, 8>(c.data()), img, jac);
    if (J) {
      for (int r = 0; r < 2; ++r)
        for (int j = 0; j < 3; ++j) (*J)(r, j) = jac.at<double>(r, 3 + j);
    }
  }
  return Vec2(img[0].x, img[0].y);
}

TEST(LensModel, ProjectAndJacobianMatchOpenCvForRationalAndEquidistantLenses) {
  std::mt19937 rng(41);
  for (const CameraIntrinsics& k :
       {rational(), fisheye(75.0), fisheye(75.0, {0.03, -0.01, 0.002, -2e-4})}) {
    const PinholeCamera cam(k);
    int n = 0;
    double worst_px = 0.0, worst_j = 0.0;
    for (int i = 0; i < 400; ++i) {
      // Directions up to 70° off the axis (the fisheye's field; the rational lens's is smaller).
      const double lim = lensModelOf(k) == LensModel::kEquidistant ? 70.0 : 45.0;
      const double th = uniform(rng, 0.0, lim) * M_PI / 180.0, ph = uniform(rng, -M_PI, M_PI);
      const double d = uniform(rng, 0.5, 20.0);
      const Vec3 p = d * Vec3(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
      Vec2 px;
      Eigen::Matrix<double, 2, 3> J, Jcv;
      ASSERT_TRUE(cam.project(p, &px, &J));
      const Vec2 ref = openCvProject(k, p, &Jcv);
      worst_px = std::max(worst_px, (px - ref).norm());
      worst_j = std::max(worst_j, (J - Jcv).norm() / (1.0 + Jcv.norm()));
      // The model's own Jacobian also matches central differences (an oracle outside OpenCV).
      const auto f = [&](const Vec3& q) {
        Vec2 out;
        cam.project(q, &out);
        return out;
      };
      Eigen::Matrix<double, 2, 3> Jfd;
      for (int j = 0; j < 3; ++j) {
        Vec3 e = Vec3::Zero();
        e(j) = 1e-6 * d;
        Jfd.col(j) = (f(p + e) - f(p - e)) / (2e-6 * d);
      }
      EXPECT_LT((J - Jfd).norm() / (1.0 + J.norm()), 1e-6);
      ++n;
    }
    EXPECT_LT(worst_px, 1e-9) << lensModelName(lensModelOf(k));
    EXPECT_LT(worst_j, 1e-7) << lensModelName(lensModelOf(k));
    EXPECT_EQ(n, 400);
  }
  // The lens matters: the fisheye is not the pinhole with the same K (else nothing was tested).
  CameraIntrinsics pin = fisheye(75.0);
  pin.distortion_model = "plumb_bob";
  Vec2 a, b;
  PinholeCamera(fisheye(75.0)).project(Vec3(1, 0.5, 1), &a);
  PinholeCamera(pin).project(Vec3(1, 0.5, 1), &b);
  EXPECT_GT((a - b).norm(), 20.0);
}

TEST(LensModel, EveryPixelUnprojectsToARayThatProjectsBackOntoIt) {
  for (const CameraIntrinsics& k : {rational(), fisheye(75.0), barrel(), fisheye(110.0)}) {
    const PinholeCamera cam(k);
    double worst = 0.0;
    int behind = 0;
    for (double v = -0.5; v <= k.height_px - 0.5; v += 16.0) {
      for (double u = -0.5; u <= k.width_px - 0.5; u += 16.0) {
        const Vec3 ray = cam.unproject(Vec2(u, v));
        ASSERT_TRUE(ray.allFinite()) << u << " " << v;
        EXPECT_NEAR(ray.norm(), 1.0, 1e-12);
        if (ray.z() <= 0.0) {
          ++behind;
          EXPECT_FALSE(cam.pixelToNormalised(Vec2(u, v)).allFinite());  // no pinhole image
        }
        Vec2 px;
        ASSERT_TRUE(cam.project(3.0 * ray, &px));
        worst = std::max(worst, (px - Vec2(u, v)).norm());
      }
    }
    EXPECT_LT(worst, 1e-8) << lensModelName(lensModelOf(k));
    // Only the 220° fisheye sees behind its own plane (its corners are 110° off the axis).
    const bool beyond_180 = lensModelOf(k) == LensModel::kEquidistant && k.fx_px < 250.0;
    EXPECT_EQ(behind > 0, beyond_180) << k.fx_px;
  }
}

TEST(LensModel, TheFlightsBarrelLensIsMonotonicOutToTheImageCorners) {
  // cv::projectPoints along the diagonal: the image radius grows with the ray's angle all the way
  // to beyond the image corner (a fold would show two rays on one pixel).
  const CameraIntrinsics k = barrel();
  const Vec2 corner(-0.5, -0.5);
  const double corner_r = (corner - Vec2(k.cx_px, k.cy_px)).norm();
  double last = 0.0;
  bool reached = false;
  for (double t = 0.01; t < 3.0; t += 0.01) {  // t = tan θ along the diagonal direction
    const Vec3 p(-0.8 * t, -0.6 * t, 1.0);
    const Vec2 px = openCvProject(k, p, nullptr);
    const double r = (px - Vec2(k.cx_px, k.cy_px)).norm();
    ASSERT_GT(r, last) << "fold at tan θ = " << t;
    last = r;
    if (r > 1.1 * corner_r) {
      reached = true;
      break;
    }
  }
  EXPECT_TRUE(reached);
}

/// Samples of the rectangle [lo, hi]'s border projected through OpenCV: the most any lies outside
/// the image [px] (≤ 0: all inside).
double worstOutsidePx(const CameraIntrinsics& k, const Vec2& lo, const Vec2& hi) {
  double worst = -1e9;
  for (int i = 0; i <= 400; ++i) {
    const double a = i / 400.0;
    for (const Vec2& s : {Vec2(lo.x() + a * (hi.x() - lo.x()), lo.y()),
                          Vec2(lo.x() + a * (hi.x() - lo.x()), hi.y()),
                          Vec2(lo.x(), lo.y() + a * (hi.y() - lo.y())),
                          Vec2(hi.x(), lo.y() + a * (hi.y() - lo.y()))}) {
      const Vec2 px = openCvProject(k, Vec3(s.x(), s.y(), 1.0), nullptr);
      const double out = std::max({-0.5 - px.x(), px.x() - (k.width_px - 0.5), -0.5 - px.y(),
                                   px.y() - (k.height_px - 0.5)});
      worst = std::max(worst, out);
    }
  }
  return worst;
}

TEST(LensFovBound, ClampsToTheLargestRectangleInsideTheUndistortedImage) {
  // A pincushion lens pulls the image edges' midpoints in: a bound at the pinhole edges leaves
  // the image and is clamped, with a warning; the clamped rectangle lies inside the image (OpenCV
  // projection) and widening it on either axis leaves it.
  CameraIntrinsics pin;
  pin.distortion = {0.12, 0.02, 0, 0, 0};
  const Vec2 s_max(1.15, 0.85), s_min = -s_max;
  const LensFovBound b = lensFovBound(PinholeCamera(pin), s_min, s_max);
  EXPECT_TRUE(b.clamped);
  EXPECT_NE(b.warning.find("clamped to"), std::string::npos) << b.warning;
  EXPECT_LE(worstOutsidePx(pin, b.s_min, b.s_max), 0.3);
  const Vec2 h = 0.5 * (b.s_max - b.s_min);
  EXPECT_NEAR((b.s_max + b.s_min).norm(), 0.0, 1e-12);  // centred as the bound is
  for (int axis = 0; axis < 2; ++axis) {
    if (h(axis) >= s_max(axis) - 1e-12) continue;  // the configured bound binds this axis
    Vec2 wider = h;
    wider(axis) *= 1.01;
    EXPECT_GT(worstOutsidePx(pin, -wider, wider), 0.0) << "axis " << axis;
  }
  std::printf("pincushion k1 0.12, k2 0.02: bound (%.4f, %.4f) clamped to (%.4f, %.4f)\n",
              s_max.x(), s_max.y(), h.x(), h.y());

  // An off-centre bound (a tilted camera's) keeps its centre.
  const LensFovBound off = lensFovBound(PinholeCamera(pin), Vec2(-0.9, -1.0), Vec2(1.1, 0.6));
  EXPECT_NEAR(0.5 * (off.s_min + off.s_max).x(), 0.1, 1e-12);
  EXPECT_NEAR(0.5 * (off.s_min + off.s_max).y(), -0.2, 1e-12);
  EXPECT_LE(worstOutsidePx(pin, off.s_min, off.s_max), 0.3);

  // A bound inside the image is returned as it is, without a warning.
  const LensFovBound in = lensFovBound(PinholeCamera(pin), Vec2(-0.5, -0.4), Vec2(0.5, 0.4));
  EXPECT_FALSE(in.clamped);
  EXPECT_TRUE(in.warning.empty());
  EXPECT_EQ(in.s_max, Vec2(0.5, 0.4));
  // A centre outside the image is an error.
  EXPECT_THROW(lensFovBound(PinholeCamera(pin), Vec2(5, 5), Vec2(6, 6)), std::invalid_argument);
}

TEST(LensFovBound, TheFlightsLensesAllowTheDefaultBoundAndAFisheyeBeyond180DegreesIsBounded) {
  const Vec2 s_max(0.9, 0.65), s_min = -s_max;
  const Vec2 big(50.0, 50.0);
  for (const CameraIntrinsics& k : {barrel(), fisheye(75.0), fisheye(110.0)}) {
    const PinholeCamera cam(k);
    // The largest rectangle the lens allows (no configured cap to speak of), checked by OpenCV.
    const LensFovBound lens = lensFovBound(cam, -big, big);
    const Vec2 h = lens.lens_half_width;
    EXPECT_TRUE(h.allFinite());
    EXPECT_GT(h.minCoeff(), 0.5);
    EXPECT_LE(worstOutsidePx(k, -h, h), 0.3) << lensModelName(cam.lensModel());
    for (int axis = 0; axis < 2; ++axis) {
      Vec2 wider = h;
      wider(axis) *= 1.01;
      EXPECT_GT(worstOutsidePx(k, -wider, wider), 0.0) << "axis " << axis;
    }
    const LensFovBound def = lensFovBound(cam, s_min, s_max);
    std::printf("%s f %.2f px: lens bound |s_x| <= %.4f, |s_y| <= %.4f; default bound %s\n",
                lensModelName(cam.lensModel()), k.fx_px, h.x(), h.y(),
                def.clamped ? def.warning.c_str() : "kept");
    EXPECT_FALSE(def.clamped);
  }
}

}  // namespace
}  // namespace pcvpc::model
