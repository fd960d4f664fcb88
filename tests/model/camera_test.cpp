// Pinhole camera with plumb-bob distortion against OpenCV's cv::projectPoints (projection and its
// d/dtvec Jacobian), finite differences, and project/unproject round trips over the whole image.

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <vector>

#include "model_test_util.hpp"
#include "pcvpc/model/camera.hpp"
#include "pcvpc/params/params.hpp"

namespace pcvpc::model {
namespace {

using test::randomVec;
using test::uniform;

/// Barrel + tangential + k3 distortion, monotonic out beyond the image corners.
CameraIntrinsics distortedIntrinsics() {
  CameraIntrinsics k;
  k.fx_px = 270.2;
  k.fy_px = 268.1;
  k.cx_px = 321.3;
  k.cy_px = 238.4;
  k.distortion = {-0.1, 0.01, 1e-3, -5e-4, 1e-3};
  return k;
}

/// Pincushion variant.
CameraIntrinsics pincushionIntrinsics() {
  CameraIntrinsics k = distortedIntrinsics();
  k.distortion = {0.06, -0.004, -7e-4, 9e-4, 0.0};
  return k;
}

void openCvProject(const CameraIntrinsics& k, const Vec3& p_c, Vec2* px,
                   Eigen::Matrix<double, 2, 3>* J) {
  const std::vector<cv::Point3d> obj{cv::Point3d(p_c.x(), p_c.y(), p_c.z())};
  const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1);
  const cv::Mat dist = (cv::Mat_<double>(1, 5) << k.distortion[0], k.distortion[1], k.distortion[2],
                        k.distortion[3], k.distortion[4]);
  std::vector<cv::Point2d> img;
  cv::Mat jac;  // 2 × (3 rvec + 3 tvec + 2 f + 2 c + 5 dist)
  cv::projectPoints(obj, cv::Mat::zeros(3, 1, CV_64F), cv::Mat::zeros(3, 1, CV_64F), K, dist, img,
                    jac);
  *px = Vec2(img[0].x, img[0].y);
  // With rvec = 0, tvec enters as p_c + tvec: d(px)/d(tvec) = d(px)/d(p_c).
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 3; ++c) (*J)(r, c) = jac.at<double>(r, 3 + c);
  }
}

TEST(PinholeCamera, ProjectMatchesOpenCvProjectPointsWithDistortion) {
  std::mt19937 rng(30);
  for (const CameraIntrinsics& k :
       {CameraIntrinsics(), distortedIntrinsics(), pincushionIntrinsics()}) {
    const PinholeCamera cam(k);
    for (int i = 0; i < 300; ++i) {
      const double z = uniform(rng, 0.3, 20.0);
      const Vec3 p(uniform(rng, -1.3, 1.3) * z, uniform(rng, -1.0, 1.0) * z, z);
      Vec2 px, px_cv;
      Eigen::Matrix<double, 2, 3> J, J_cv;
      ASSERT_TRUE(cam.project(p, &px, &J));
      openCvProject(k, p, &px_cv, &J_cv);
      EXPECT_LT((px - px_cv).norm(), 1e-9) << p.transpose();
      EXPECT_LT((J - J_cv).norm(), 1e-9 * (1.0 + J_cv.norm())) << p.transpose();
      EXPECT_LT((cam.normalisedToPixel(homogeneous(p)) - px_cv).norm(), 1e-9);
    }
  }
}

TEST(PinholeCamera, ProjectJacobianMatchesCentralDifferences) {
  std::mt19937 rng(31);
  const PinholeCamera cam(distortedIntrinsics());
  for (int i = 0; i < 200; ++i) {
    const double z = uniform(rng, 0.5, 10.0);
    const Vec3 p(uniform(rng, -1.2, 1.2) * z, uniform(rng, -0.9, 0.9) * z, z);
    Eigen::Matrix<double, 2, 3> J;
    Vec2 px;
    ASSERT_TRUE(cam.project(p, &px, &J));
    const Eigen::Matrix<double, 2, 3> fd = test::centralDifference<2, 3>(
        [&](const Vec3& y) {
          Vec2 out;
          cam.project(y, &out);
          return out;
        },
        p, 1e-6 * z);
    EXPECT_LT(test::relativeError(J, fd), 1e-7);
  }
}

TEST(PinholeCamera, ProjectRejectsPointsBehindTheCamera) {
  const PinholeCamera cam;
  Vec2 px(7, 7);
  EXPECT_FALSE(cam.project(Vec3(0, 0, 0), &px));
  EXPECT_FALSE(cam.project(Vec3(1, 0, -1), &px));
  EXPECT_FALSE(cam.project(Vec3(1, 0, std::nan("")), &px));
  EXPECT_EQ(px, Vec2(7, 7));
  EXPECT_TRUE(cam.project(Vec3(0, 0, 1), &px));
  EXPECT_LT((px - Vec2(319.5, 239.5)).norm(), 1e-12);
}

TEST(PinholeCamera, UnprojectProjectRoundTripAcrossTheImageWithinMicroPixel) {
  for (const CameraIntrinsics& k :
       {CameraIntrinsics(), distortedIntrinsics(), pincushionIntrinsics()}) {
    const PinholeCamera cam(k);
    double worst = 0.0, worst_xy = 0.0;
    // Every 4 px including the outermost pixel edges (corners are the hardest).
    for (double v = -0.5; v <= k.height_px - 0.5 + 1e-9; v += (k.height_px) / 120.0) {
      for (double u = -0.5; u <= k.width_px - 0.5 + 1e-9; u += (k.width_px) / 160.0) {
        const Vec2 px(u, v);
        ASSERT_TRUE(cam.inImage(px));
        const Vec3 ray = cam.unproject(px);
        EXPECT_NEAR(ray.norm(), 1.0, 1e-14);
        Vec2 back;
        ASSERT_TRUE(cam.project(ray * 3.7, &back));
        worst = std::max(worst, (back - px).norm());
        // Normalised-coordinate round trip: undistort(distort(xy)) = xy.
        const Vec2 xy = cam.pixelToNormalised(px);
        worst_xy = std::max(worst_xy, (cam.undistort(cam.distort(xy)) - xy).norm());
        EXPECT_LT((cam.normalisedToPixel(xy) - px).norm(), 1e-6);
      }
    }
    EXPECT_LT(worst, 1e-6) << "worst round-trip error [px]";
    EXPECT_LT(worst_xy, 1e-10);
  }
}

TEST(PinholeCamera, UndistortAgreesWithOpenCvUndistortPoints) {
  // Independent inversion (OpenCV's fixed-point iteration, run to convergence) near the centre.
  const CameraIntrinsics k = distortedIntrinsics();
  const PinholeCamera cam(k);
  const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1);
  const cv::Mat dist = (cv::Mat_<double>(1, 5) << k.distortion[0], k.distortion[1], k.distortion[2],
                        k.distortion[3], k.distortion[4]);
  std::vector<cv::Point2d> px{{100, 80}, {320, 240}, {500, 400}, {600, 30}, {20, 460}};
  std::vector<cv::Point2d> out;
  cv::undistortPoints(px, out, K, dist, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT, 200, 0));
  for (std::size_t i = 0; i < px.size(); ++i) {
    const Vec2 xy = cam.pixelToNormalised(Vec2(px[i].x, px[i].y));
    EXPECT_LT((xy - Vec2(out[i].x, out[i].y)).norm(), 1e-8) << i;
  }
}

TEST(PinholeCamera, InImageUsesPixelCentreConventionAndBorder) {
  const PinholeCamera cam;
  EXPECT_TRUE(cam.inImage(Vec2(-0.5, -0.5)));
  EXPECT_TRUE(cam.inImage(Vec2(639.5, 479.5)));
  EXPECT_FALSE(cam.inImage(Vec2(639.6, 100)));
  EXPECT_FALSE(cam.inImage(Vec2(100, -0.6)));
  EXPECT_FALSE(cam.inImage(Vec2(5, 100), 10.0));
  EXPECT_TRUE(cam.inImage(Vec2(10, 100), 10.0));
  EXPECT_FALSE(cam.hasDistortion());
  EXPECT_TRUE(PinholeCamera(distortedIntrinsics()).hasDistortion());
}

TEST(CameraParams, LoadReadsEveryFieldAndRejectsBadValues) {
  const auto k = params::loadParamsFromString<CameraIntrinsics>(
      "width_px: 800\nheight_px: 600\nfx_px: 300\nfy_px: 301\ncx_px: 399.5\ncy_px: 299.5\n"
      "distortion: [-0.1, 0.01, 0.001, -0.0005, 0.0]\n");
  EXPECT_EQ(k.width_px, 800);
  EXPECT_EQ(k.height_px, 600);
  EXPECT_EQ(k.fy_px, 301);
  EXPECT_EQ(k.cy_px, 299.5);
  EXPECT_EQ(k.distortion[0], -0.1);
  EXPECT_EQ(k.distortion[3], -0.0005);
  EXPECT_THROW(params::loadParamsFromString<CameraIntrinsics>("distortion: [0, 0, 0, 0]\n"),
               params::ConfigError);
  EXPECT_THROW(params::loadParamsFromString<CameraIntrinsics>("fx_px: -3\n"), params::ConfigError);
  EXPECT_THROW(params::loadParamsFromString<CameraIntrinsics>("focal: 3\n"), params::ConfigError);

  const auto m = params::loadParamsFromString<CameraMount>(
      "q_bc: [0.0, 0.0, 0.0, 1.0]\np_cb_b: [0.2, 0.0, -0.1]\n");
  EXPECT_LT((m.q_bc.coeffs() - Quat(0, 0, 0, 1).coeffs()).norm(), 1e-15);  // (w, x, y, z) order
  EXPECT_EQ(m.p_cb_b, Vec3(0.2, 0.0, -0.1));
  const auto defaults = params::loadParamsFromString<CameraMount>("{}");
  EXPECT_LT((defaults.q_bc.coeffs() - Quat(0.5, -0.5, 0.5, -0.5).coeffs()).norm(), 1e-15);
  EXPECT_THROW(params::loadParamsFromString<CameraMount>("q_bc: [2, 0, 0, 0]\n"),
               params::ConfigError);
}

TEST(CameraMount, DefaultMountLooksForwardWithImageAxesRightAndDown) {
  // DESIGN §2: B is x forward, y left, z up; C is z optical axis, x right, y down.
  const Quat q_bc = CameraMount().q_bc;
  EXPECT_LT((q_bc * Vec3::UnitZ() - Vec3::UnitX()).norm(), 1e-15);  // optical axis = forward
  EXPECT_LT((q_bc * Vec3::UnitX() + Vec3::UnitY()).norm(), 1e-15);  // image right = -left
  EXPECT_LT((q_bc * Vec3::UnitY() + Vec3::UnitZ()).norm(), 1e-15);  // image down = -up
}

TEST(CameraMount, TiltedUpTurnsTheOpticalAxisUpAndKeepsTheImageRowsLevel) {
  const double a = 20.0 * M_PI / 180.0;
  const CameraMount m = tiltedUp(CameraMount(), a);
  // Optical axis forward and up by a, image x still to the body's right, image y still in the
  // body's x-z plane (level rows).
  EXPECT_NEAR((m.q_bc * Vec3::UnitZ() - Vec3(std::cos(a), 0.0, std::sin(a))).norm(), 0.0, 1e-12);
  EXPECT_NEAR((m.q_bc * Vec3::UnitX() - Vec3(0.0, -1.0, 0.0)).norm(), 0.0, 1e-12);
  EXPECT_EQ(m.p_cb_b, CameraMount().p_cb_b);
  // A far point straight ahead at the camera's height, body level: below the image centre at
  // s_y = tan(a); the body pitched forward by a brings it to the centre.
  const Vec3 ahead(1e6, 0.0, 0.0);
  const Vec3 p_c = m.q_bc.conjugate() * (ahead - m.p_cb_b);
  EXPECT_NEAR(p_c.y() / p_c.z(), std::tan(a), 1e-6);
  EXPECT_NEAR(p_c.x() / p_c.z(), 0.0, 1e-9);
  const Quat pitched(Eigen::AngleAxisd(a, Vec3::UnitY()));  // nose down: +y_b rotation
  const Vec3 q_c = (pitched * m.q_bc).conjugate() * ahead;
  EXPECT_NEAR(q_c.y() / q_c.z(), 0.0, 1e-9);
}

}  // namespace
}  // namespace pcvpc::model
