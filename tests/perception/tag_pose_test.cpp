// PnP of the square tag: corner order, exact recovery by both methods, reprojection error and
// undistortion against OpenCV.
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <random>
#include <vector>

#include "pcvpc/perception/synthetic_tag.hpp"
#include "pcvpc/perception/tag_pose.hpp"

namespace pcvpc::perception {
namespace {

using model::Quat;
using model::Vec2;
using model::Vec3;

model::CameraIntrinsics distortedCamera() {
  model::CameraIntrinsics k;
  k.distortion = {-0.28, 0.07, 0.0005, -0.0003, 0.0};
  return k;
}

double angleBetween(const Quat& a, const Quat& b) { return a.angularDistance(b); }

TEST(TagPose, ObjectPointsFollowAprilTagsDetectionOrder) {
  // Detect a rendered, rolled and tilted tag with the AprilTag library itself and check that its
  // i-th corner is the projection of the i-th object point (the IPPE_SQUARE order).
  testing::SyntheticTagScene s;
  s.p_c = Vec3(0.4, -0.3, 4.0);
  s.q_ct = testing::facingCameraQuat(s.p_c, 0.4, 0.9);
  const image_t f = testing::renderSyntheticTag(s);
  std::array<Vec2, 4> truth;
  ASSERT_TRUE(testing::trueCornersPx(s, &truth));

  apriltag_family_t* tf = tag36h11_create();
  apriltag_detector_t* td = apriltag_detector_create();
  apriltag_detector_add_family_bits(td, tf, 1);
  td->nthreads = 1;
  image_u8_t im{f.width, f.height, f.stride, const_cast<std::uint8_t*>(f.data.data())};
  zarray_t* dets = apriltag_detector_detect(td, &im);
  ASSERT_EQ(zarray_size(dets), 1);
  apriltag_detection_t* d = nullptr;
  zarray_get(dets, 0, &d);
  for (int i = 0; i < 4; ++i) {
    const Vec2 p(d->p[i][0] - 0.5, d->p[i][1] - 0.5);  // AprilTag pixel centres are at +0.5
    EXPECT_LT((p - truth[i]).norm(), 0.5) << "corner " << i;
  }
  // And the object points are the ones the projection used.
  const std::array<Vec3, 4> obj = tagObjectPoints(1.0);
  const model::PinholeCamera cam(s.camera);
  for (int i = 0; i < 4; ++i) {
    Vec2 px;
    ASSERT_TRUE(cam.project(s.q_ct * obj[i] + s.p_c, &px));
    EXPECT_LT((px - truth[i]).norm(), 1e-9);
  }
  apriltag_detections_destroy(dets);
  apriltag_detector_destroy(td);
  tag36h11_destroy(tf);
}

TEST(TagPose, BothMethodsRecoverTheExactPoseFromExactCorners) {
  for (const bool distorted : {false, true}) {
    const model::CameraIntrinsics k = distorted ? distortedCamera() : model::CameraIntrinsics();
    const model::PinholeCamera cam(k);
    int checked = 0;
    for (const testing::TagView& v : testing::sampleTagViews(11, 60)) {
      std::array<Vec2, 4> c;
      bool ok = true;
      for (int i = 0; i < 4; ++i) {
        ok &= cam.project(v.q_ct * tagObjectPoints(1.0)[i] + v.p_c, &c[i]) && cam.inImage(c[i]);
      }
      if (!ok) continue;
      for (const PoseMethod m : {PoseMethod::kIppe, PoseMethod::kAprilTag}) {
        const TagPose pose = solveTagPose(c, cam, 1.0, m);
        ASSERT_TRUE(pose.ok) << "method " << int(m) << ", view at " << v.p_c.transpose();
        // AprilTag's orthogonal iteration stops at ~1e-6 px; IPPE (+LM) is exact.
        EXPECT_LT((pose.p_c - v.p_c).norm(), 1e-5 * v.distance_m) << "method " << int(m);
        EXPECT_LT(angleBetween(pose.q_ct, v.q_ct), 1e-5) << "method " << int(m);
        EXPECT_LT(pose.reprojection_error_px, 1e-4) << "method " << int(m);
      }
      ++checked;
    }
    EXPECT_GT(checked, 40);
  }
}

TEST(TagPose, SurvivesOpenCvsIppeSquareNanCase) {
  // Exact corners of a real view for which OpenCV 4.6's SOLVEPNP_IPPE_SQUARE returns NaN.
  const model::PinholeCamera cam;
  const std::array<Vec2, 4> c{
      Vec2(417.84982665338282, 189.95675899375348), Vec2(521.37326568799676, 107.05040759027662),
      Vec2(392.31469806564178, -0.10917522829890913), Vec2(334.20867516353468, 122.32256487636359)};
  const TagPose a = solveTagPose(c, cam, 1.0, PoseMethod::kIppe);
  const TagPose b = solveTagPose(c, cam, 1.0, PoseMethod::kAprilTag);
  ASSERT_TRUE(a.ok && b.ok);
  EXPECT_LT((a.p_c - b.p_c).norm(), 1e-5);
  EXPECT_LT(a.reprojection_error_px, 1e-4);
}

TEST(TagPose, TagSizeScalesTheTranslation) {
  const model::PinholeCamera cam;
  const testing::TagView v = testing::sampleTagViews(3, 1)[0];
  std::array<Vec2, 4> c;
  for (int i = 0; i < 4; ++i)
    ASSERT_TRUE(cam.project(v.q_ct * tagObjectPoints(0.25)[i] + v.p_c, &c[i]));
  const TagPose pose = solveTagPose(c, cam, 0.25, PoseMethod::kIppe);
  ASSERT_TRUE(pose.ok);
  EXPECT_LT((pose.p_c - v.p_c).norm(), 1e-6);
  const TagPose wrong = solveTagPose(c, cam, 1.0, PoseMethod::kIppe);
  EXPECT_NEAR(wrong.p_c.norm() / v.p_c.norm(), 4.0, 1e-6);
}

TEST(TagPose, ReprojectionErrorMatchesOpenCvProjectPoints) {
  const model::CameraIntrinsics k = distortedCamera();
  const model::PinholeCamera cam(k);
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 0.7);
  for (const testing::TagView& v : testing::sampleTagViews(21, 20)) {
    std::array<Vec2, 4> c;
    std::vector<cv::Point3d> obj;
    for (int i = 0; i < 4; ++i) {
      const Vec3 o = tagObjectPoints(1.0)[i];
      obj.emplace_back(o.x(), o.y(), o.z());
      ASSERT_TRUE(cam.project(v.q_ct * o + v.p_c, &c[i]));
      c[i] += Vec2(n(rng), n(rng));
    }
    const Eigen::AngleAxisd aa(v.q_ct);
    const cv::Vec3d rvec(aa.axis().x() * aa.angle(), aa.axis().y() * aa.angle(),
                         aa.axis().z() * aa.angle());
    const cv::Vec3d tvec(v.p_c.x(), v.p_c.y(), v.p_c.z());
    const cv::Matx33d K(k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1);
    const cv::Vec<double, 5> D(k.distortion[0], k.distortion[1], k.distortion[2], k.distortion[3],
                               k.distortion[4]);
    std::vector<cv::Point2d> proj;
    cv::projectPoints(obj, rvec, tvec, K, D, proj);
    double sum = 0.0;
    for (int i = 0; i < 4; ++i)
      sum += std::pow(proj[i].x - c[i].x(), 2) + std::pow(proj[i].y - c[i].y(), 2);
    EXPECT_NEAR(reprojectionErrorPx(c, cam, 1.0, v.p_c, v.q_ct), std::sqrt(sum / 4.0), 1e-9);
  }
}

TEST(TagPose, CameraUndistortionAgreesWithOpenCv) {
  // Oracle: OpenCV's forward model (projectPoints) must map our undistorted ray back onto the
  // pixel everywhere; where OpenCV's own iterative undistortPoints converges (it does not in the
  // far corners of this strong barrel distortion), both must agree.
  const model::CameraIntrinsics k = distortedCamera();
  const model::PinholeCamera cam(k);
  const cv::Matx33d K(k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1);
  const cv::Vec<double, 5> D(k.distortion[0], k.distortion[1], k.distortion[2], k.distortion[3],
                             k.distortion[4]);
  std::vector<cv::Point2d> px, xy_cv;
  for (int v = 0; v < 480; v += 40) {
    for (int u = 0; u < 640; u += 40) px.emplace_back(u, v);
  }
  cv::undistortPoints(
      px, xy_cv, K, D, cv::noArray(), cv::noArray(),
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-15));
  std::vector<cv::Point3d> rays_ours, rays_cv;
  for (std::size_t i = 0; i < px.size(); ++i) {
    const Vec2 xy = cam.pixelToNormalised(Vec2(px[i].x, px[i].y));
    rays_ours.emplace_back(xy.x(), xy.y(), 1.0);
    rays_cv.emplace_back(xy_cv[i].x, xy_cv[i].y, 1.0);
  }
  std::vector<cv::Point2d> back_ours, back_cv;
  cv::projectPoints(rays_ours, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, back_ours);
  cv::projectPoints(rays_cv, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, back_cv);
  int compared = 0;
  for (std::size_t i = 0; i < px.size(); ++i) {
    EXPECT_LT(cv::norm(back_ours[i] - px[i]), 1e-6) << px[i];
    if (cv::norm(back_cv[i] - px[i]) > 1e-6) continue;  // OpenCV did not converge here
    EXPECT_NEAR(rays_ours[i].x, xy_cv[i].x, 1e-7) << px[i];
    EXPECT_NEAR(rays_ours[i].y, xy_cv[i].y, 1e-7) << px[i];
    ++compared;
  }
  EXPECT_GT(compared, static_cast<int>(px.size()) / 2);
}

TEST(TagPose, MethodsAgreeOnNoisyCorners) {
  const model::PinholeCamera cam;
  std::mt19937 rng(9);
  std::normal_distribution<double> n(0.0, 0.15);
  int checked = 0;
  for (const testing::TagView& v : testing::sampleTagViews(31, 80)) {
    std::array<Vec2, 4> c;
    bool ok = true;
    for (int i = 0; i < 4; ++i) ok &= cam.project(v.q_ct * tagObjectPoints(1.0)[i] + v.p_c, &c[i]);
    if (!ok || testing::minEdgePx(c) < 24.0) continue;
    for (Vec2& p : c) p += Vec2(n(rng), n(rng));
    const TagPose a = solveTagPose(c, cam, 1.0, PoseMethod::kIppe);
    const TagPose b = solveTagPose(c, cam, 1.0, PoseMethod::kAprilTag);
    ASSERT_TRUE(a.ok && b.ok);
    EXPECT_LT(std::abs(a.p_c.norm() - b.p_c.norm()) / v.distance_m, 0.01);
    ++checked;
  }
  EXPECT_GT(checked, 30);
}

TEST(TagPose, DegenerateCornersAreNotAPose) {
  const model::PinholeCamera cam;
  const std::array<Vec2, 4> point{Vec2(300, 200), Vec2(300, 200), Vec2(300, 200), Vec2(300, 200)};
  const std::array<Vec2, 4> line{Vec2(100, 200), Vec2(200, 200), Vec2(300, 200), Vec2(400, 200)};
  for (const PoseMethod m : {PoseMethod::kIppe, PoseMethod::kAprilTag}) {
    EXPECT_FALSE(solveTagPose(point, cam, 1.0, m).ok);
    const TagPose l = solveTagPose(line, cam, 1.0, m);
    EXPECT_TRUE(!l.ok || l.reprojection_error_px > 1.0);
  }
}

}  // namespace
}  // namespace pcvpc::perception
