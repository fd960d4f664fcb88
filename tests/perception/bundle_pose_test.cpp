// The joint PnP of a tag bundle (bundle_pose.hpp) against geometry and OpenCV: exact corners give
// back the pose from a wrong start; with noisy corners and equal weights it is OpenCV's
// iterative PnP on the same points; an integer weight equals repeating a tag's points in OpenCV.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <random>
#include <vector>

#include "pcvpc/perception/bundle_pose.hpp"
#include "pcvpc/perception/tag_pose.hpp"

namespace pcvpc::perception {
namespace {

using model::Quat;
using model::Vec2;
using model::Vec3;

constexpr double kDeg = M_PI / 180.0;

/// Three faces of a 1.25 m post (as config/scenarios/orbit_post.yaml).
std::vector<BundleTag> post() {
  const auto face = [](int id, double yaw_deg, const Vec3& p_l) {
    BundleTag t;
    t.id = id;
    t.size_m = 1.0;
    t.p_l = p_l;
    t.q_lt = Quat(Eigen::AngleAxisd(yaw_deg * kDeg, Vec3::UnitY()));
    return t;
  };
  return {face(20, 0.0, Vec3(0, 0, -0.625)), face(21, 90.0, Vec3(-0.625, 0, 0)),
          face(23, -90.0, Vec3(0.625, 0, 0))};
}

model::PinholeCamera camera(bool distorted) {
  model::CameraIntrinsics k;
  if (distorted) k.distortion = {-0.28, 0.07, 0.0005, -0.0003, 0.0};
  return model::PinholeCamera(k);
}

/// L seen from 6 m, 35° round from the front face (faces 20 and 23 in view), slightly above.
void truthPose(Vec3* p_cl, Quat* q_cl) {
  *q_cl = Quat(Eigen::AngleAxisd(-35.0 * kDeg, Vec3::UnitY()) *
               Eigen::AngleAxisd(8.0 * kDeg, Vec3::UnitX()));
  *p_cl = Vec3(0.3, 0.4, 6.0);
}

std::vector<BundleObservation> observe(const std::vector<BundleTag>& tags, const Vec3& p_cl,
                                       const Quat& q_cl, const model::PinholeCamera& cam,
                                       double noise_px, std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, noise_px);
  std::vector<BundleObservation> obs;
  for (const BundleTag& t : tags) {
    BundleObservation o;
    o.tag = t;
    const std::array<Vec3, 4> X = bundleCornersInL(t);
    for (int j = 0; j < 4; ++j) {
      EXPECT_TRUE(cam.project(q_cl * X[j] + p_cl, &o.corners_px[j]));
      if (noise_px > 0.0) o.corners_px[j] += Vec2(n(*rng), n(*rng));
    }
    o.q_ct = q_cl * t.q_lt;
    o.p_c = q_cl * t.p_l + p_cl;
    obs.push_back(o);
  }
  return obs;
}

TEST(BundlePose, ExactCornersGiveThePoseBackFromAPerturbedStart) {
  Vec3 p_cl;
  Quat q_cl;
  truthPose(&p_cl, &q_cl);
  for (const bool distorted : {false, true}) {
    const model::PinholeCamera cam = camera(distorted);
    std::vector<BundleObservation> obs =
        observe({post()[0], post()[2]}, p_cl, q_cl, cam, 0.0, nullptr);
    // Both single-tag starts off by a few degrees and decimetres.
    obs[0].q_ct = Quat(Eigen::AngleAxisd(4.0 * kDeg, Vec3(1, 2, 0).normalized())) * obs[0].q_ct;
    obs[0].p_c += Vec3(0.2, -0.1, 0.3);
    obs[1].q_ct = Quat(Eigen::AngleAxisd(-6.0 * kDeg, Vec3(0, 1, 1).normalized())) * obs[1].q_ct;
    obs[1].p_c += Vec3(-0.3, 0.0, -0.4);
    obs[1].weight = 0.3;
    const BundlePose b = solveBundlePose(obs, cam);
    ASSERT_TRUE(b.ok);
    EXPECT_LT((b.p_c - p_cl).norm(), 1e-8) << distorted;
    EXPECT_LT(b.q_cl.angularDistance(q_cl), 1e-9) << distorted;
    EXPECT_LT(b.reprojection_error_px, 1e-6);
    ASSERT_EQ(b.tag_errors_px.size(), 2u);
    EXPECT_GT(b.iterations, 0);
  }
}

TEST(BundlePose, TheLandmarkPoseOfOneTagIsItsPoseComposedWithItsPoseInL) {
  Vec3 p_cl;
  Quat q_cl;
  truthPose(&p_cl, &q_cl);
  for (const BundleTag& t : post()) {
    Vec3 p;
    Quat q;
    landmarkPoseFromTag(t, q_cl * t.p_l + p_cl, q_cl * t.q_lt, &p, &q);
    EXPECT_LT((p - p_cl).norm(), 1e-12);
    EXPECT_LT(q.angularDistance(q_cl), 1e-12);
  }
}

/// OpenCV's iterative PnP (Levenberg–Marquardt) on undistorted normalised points, started at the
/// truth; `repeat[i]` copies of tag i's points.
void openCvPose(const std::vector<BundleObservation>& obs, const model::PinholeCamera& cam,
                const std::vector<int>& repeat, const Vec3& p0, const Quat& q0, Vec3* p, Quat* q) {
  std::vector<cv::Point3d> X;
  std::vector<cv::Point2d> x;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const std::array<Vec3, 4> c = bundleCornersInL(obs[i].tag);
    for (int r = 0; r < repeat[i]; ++r) {
      for (int j = 0; j < 4; ++j) {
        X.emplace_back(c[j].x(), c[j].y(), c[j].z());
        const Vec2 xy = cam.pixelToNormalised(obs[i].corners_px[j]);
        x.emplace_back(xy.x(), xy.y());
      }
    }
  }
  const Eigen::AngleAxisd aa(q0);
  cv::Mat rvec = (cv::Mat_<double>(3, 1) << aa.axis().x() * aa.angle(), aa.axis().y() * aa.angle(),
                  aa.axis().z() * aa.angle());
  cv::Mat tvec = (cv::Mat_<double>(3, 1) << p0.x(), p0.y(), p0.z());
  ASSERT_TRUE(cv::solvePnP(X, x, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec, true,
                           cv::SOLVEPNP_ITERATIVE));
  cv::solvePnPRefineLM(
      X, x, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec,
      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-15));
  const Vec3 r(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
  *q = r.norm() > 0 ? Quat(Eigen::AngleAxisd(r.norm(), r.normalized())) : Quat::Identity();
  *p = Vec3(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
}

TEST(BundlePose, NoisyCornersGiveOpenCvsLeastSquaresPoseAndWeightsActAsRepeatedPoints) {
  Vec3 p_cl;
  Quat q_cl;
  truthPose(&p_cl, &q_cl);
  const model::PinholeCamera cam = camera(true);
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<BundleObservation> obs =
        observe({post()[0], post()[2]}, p_cl, q_cl, cam, 0.5, &rng);
    for (const std::vector<int> repeat : {std::vector<int>{1, 1}, std::vector<int>{3, 1}}) {
      obs[0].weight = repeat[0];
      obs[1].weight = repeat[1];
      const BundlePose b = solveBundlePose(obs, cam);
      ASSERT_TRUE(b.ok);
      Vec3 p_cv;
      Quat q_cv;
      openCvPose(obs, cam, repeat, p_cl, q_cl, &p_cv, &q_cv);
      EXPECT_LT((b.p_c - p_cv).norm(), 1e-6) << trial;
      EXPECT_LT(b.q_cl.angularDistance(q_cv), 1e-6) << trial;
      // Noise moves the solution, so the comparison is not trivially the truth.
      EXPECT_GT((b.p_c - p_cl).norm(), 1e-5) << trial;
    }
  }
}

TEST(BundlePose, NoObservationOrABadWeightIsNotAPose) {
  const model::PinholeCamera cam = camera(false);
  EXPECT_FALSE(solveBundlePose({}, cam).ok);
  Vec3 p_cl;
  Quat q_cl;
  truthPose(&p_cl, &q_cl);
  std::vector<BundleObservation> obs = observe({post()[0]}, p_cl, q_cl, cam, 0.0, nullptr);
  obs[0].weight = 0.0;
  EXPECT_FALSE(solveBundlePose(obs, cam).ok);
  obs[0].weight = std::nan("");
  EXPECT_FALSE(solveBundlePose(obs, cam).ok);
}

}  // namespace
}  // namespace pcvpc::perception
