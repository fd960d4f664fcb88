#include "pcvpc/perception/tag_pose.hpp"

#include <apriltag/apriltag.h>
#include <apriltag/apriltag_pose.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

namespace pcvpc::perception {

using model::Quat;
using model::Vec2;
using model::Vec3;

PoseMethod poseMethodFromString(const std::string& name) {
  if (name == "ippe") return PoseMethod::kIppe;
  if (name == "apriltag") return PoseMethod::kAprilTag;
  throw std::invalid_argument("unknown pose_method '" + name + "' (ippe | apriltag)");
}

std::array<Vec3, 4> tagObjectPoints(double s) {
  const double h = 0.5 * s;
  return {Vec3(-h, h, 0.0), Vec3(h, h, 0.0), Vec3(h, -h, 0.0), Vec3(-h, -h, 0.0)};
}

double reprojectionErrorPx(const std::array<Vec2, 4>& corners_px,
                           const model::PinholeCamera& camera, double tag_size_m, const Vec3& p_c,
                           const Quat& q_ct) {
  const std::array<Vec3, 4> obj = tagObjectPoints(tag_size_m);
  double sum = 0.0;
  for (int i = 0; i < 4; ++i) {
    Vec2 px;
    if (!camera.project(q_ct * obj[i] + p_c, &px)) return std::numeric_limits<double>::infinity();
    sum += (px - corners_px[i]).squaredNorm();
  }
  return std::sqrt(sum / 4.0);
}

namespace {

/// matd_t is {nrows, ncols, data[]} allocated with one malloc (matd_destroy() is free(), but the
/// Debian library does not export it).
matd_t* newMatd3x3(const cv::Mat& H) {
  auto* m = static_cast<matd_t*>(std::calloc(1, sizeof(matd_t) + 9 * sizeof(double)));
  if (m == nullptr) return nullptr;
  m->nrows = 3;
  m->ncols = 3;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m->data[r * 3 + c] = H.at<double>(r, c);
  }
  return m;
}

/// True for a strictly convex quadrilateral with a non-negligible area (normalised units).
/// estimate_tag_pose() aborts (an assert in its SVD) on degenerate input, so this guards both.
bool isProperQuad(const std::array<Vec2, 4>& xy) {
  double sign = 0.0;
  for (int i = 0; i < 4; ++i) {
    const Vec2 a = xy[(i + 1) % 4] - xy[i], b = xy[(i + 2) % 4] - xy[(i + 1) % 4];
    const double cross = a.x() * b.y() - a.y() * b.x();
    if (!(std::abs(cross) > 1e-10)) return false;
    if (sign != 0.0 && cross * sign < 0.0) return false;
    sign = cross;
  }
  return true;
}

bool solveIppe(const std::array<Vec2, 4>& xy, double s, bool refine_lm, Vec3* t, Quat* q) {
  std::vector<cv::Point3d> obj;
  for (const Vec3& p : tagObjectPoints(s)) obj.emplace_back(p.x(), p.y(), p.z());
  std::vector<cv::Point2d> img;
  for (const Vec2& p : xy) img.emplace_back(p.x(), p.y());
  cv::Mat rvec, tvec;
  // OpenCV 4.6's IPPE_SQUARE occasionally returns NaN for perfectly good (often exact) input
  // (seen in tests here and reported by others); the general planar IPPE solves the same problem.
  bool ok = false;
  for (const int flag : {cv::SOLVEPNP_IPPE_SQUARE, cv::SOLVEPNP_IPPE}) {
    try {
      ok = cv::solvePnP(obj, img, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec, false,
                        flag);
    } catch (const cv::Exception&) {
      ok = false;
    }
    ok = ok && cv::checkRange(rvec) && cv::checkRange(tvec);
    if (ok) break;
  }
  if (!ok) return false;
  // IPPE is exact for a noise-free homography but does not minimise the reprojection error;
  // a few Levenberg–Marquardt steps do (measured: worst-case bearing error 0.08° -> 0.012°).
  if (refine_lm) {
    try {
      cv::solvePnPRefineLM(obj, img, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec);
    } catch (const cv::Exception&) {
      return false;
    }
  }
  if (!cv::checkRange(rvec) || !cv::checkRange(tvec)) return false;
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d Re;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) Re(r, c) = R.at<double>(r, c);
  }
  *t = Vec3(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  *q = Quat(Re).normalized();
  return true;
}

bool solveAprilTag(const std::array<Vec2, 4>& xy, double s, Vec3* t, Quat* q) {
  // A detection in normalised coordinates (fx = fy = 1, cx = cy = 0): corners p and the
  // homography H from the ideal tag (±1, ±1) onto them, as the detector would have produced.
  static constexpr double kIdeal[4][2] = {{-1, 1}, {1, 1}, {1, -1}, {-1, -1}};
  std::vector<cv::Point2f> src, dst;
  for (int i = 0; i < 4; ++i) {
    src.emplace_back(static_cast<float>(kIdeal[i][0]), static_cast<float>(kIdeal[i][1]));
    dst.emplace_back(static_cast<float>(xy[i].x()), static_cast<float>(xy[i].y()));
  }
  cv::Mat H;
  try {
    H = cv::getPerspectiveTransform(src, dst, cv::DECOMP_LU);
  } catch (const cv::Exception&) {
    return false;
  }
  if (H.empty() || !cv::checkRange(H)) return false;
  apriltag_detection_t det{};
  det.H = newMatd3x3(H);
  if (det.H == nullptr) return false;
  for (int i = 0; i < 4; ++i) {
    det.p[i][0] = xy[i].x();
    det.p[i][1] = xy[i].y();
  }
  apriltag_detection_info_t info{&det, s, 1.0, 1.0, 0.0, 0.0};
  apriltag_pose_t pose{nullptr, nullptr};
  estimate_tag_pose(&info, &pose);
  std::free(det.H);
  if (pose.R == nullptr || pose.t == nullptr) {
    std::free(pose.R);
    std::free(pose.t);
    return false;
  }
  Eigen::Matrix3d Re;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) Re(r, c) = MATD_EL(pose.R, r, c);
  }
  *t = Vec3(MATD_EL(pose.t, 0, 0), MATD_EL(pose.t, 1, 0), MATD_EL(pose.t, 2, 0));
  std::free(pose.R);
  std::free(pose.t);
  if (!Re.allFinite()) return false;
  *q = Quat(Re).normalized();
  return true;
}

}  // namespace

std::vector<Vec2> undistortPixels(const std::vector<Vec2>& px, const model::PinholeCamera& camera) {
  std::vector<Vec2> out(px.size(), Vec2::Constant(std::numeric_limits<double>::quiet_NaN()));
  if (px.empty()) return out;
  const model::CameraIntrinsics& k = camera.intrinsics();
  const cv::Matx33d K(k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1);
  const std::array<double, 8>& c = camera.lensCoefficients();
  std::vector<cv::Point2d> src, dst;
  src.reserve(px.size());
  for (const Vec2& p : px) src.emplace_back(p.x(), p.y());
  const cv::TermCriteria crit(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12);
  switch (camera.lensModel()) {
    case model::LensModel::kEquidistant:
      cv::fisheye::undistortPoints(src, dst, K, cv::Vec4d(c[0], c[1], c[2], c[3]), cv::noArray(),
                                   cv::noArray(), crit);
      break;
    case model::LensModel::kRationalPolynomial:
      cv::undistortPoints(src, dst, K, cv::Matx<double, 1, 8>(c.data()), cv::noArray(),
                          cv::noArray(), crit);
      break;
    case model::LensModel::kPlumbBob:
      cv::undistortPoints(src, dst, K, cv::Matx<double, 1, 5>(c.data()), cv::noArray(),
                          cv::noArray(), crit);
      break;
  }
  const auto onto = [&](const Vec2& xy, const Vec2& p) {
    return xy.allFinite() && (camera.normalisedToPixel(xy) - p).norm() < 1e-3;
  };
  for (std::size_t i = 0; i < px.size(); ++i) {
    // OpenCV answers something for every pixel: keep only what maps back onto it (an equidistant
    // point beyond 90°, or a barrel beyond its fold, does not). cv::undistortPoints' fixed-point
    // iteration diverges near the corners of a strong barrel (k1 = −0.3 beyond r ≈ 1.3) where the
    // lens is still invertible: there the camera model's Newton iteration answers.
    const Vec2 xy(dst[i].x, dst[i].y);
    if (onto(xy, px[i])) {
      out[i] = xy;
    } else if (const Vec2 n = camera.pixelToNormalised(px[i]); onto(n, px[i])) {
      out[i] = n;
    }
  }
  return out;
}

TagPose solveTagPose(const std::array<Vec2, 4>& corners_px, const model::PinholeCamera& camera,
                     double tag_size_m, PoseMethod method, bool refine_lm) {
  TagPose out;
  std::array<Vec2, 4> xy;
  const std::vector<Vec2> und =
      undistortPixels(std::vector<Vec2>(corners_px.begin(), corners_px.end()), camera);
  for (int i = 0; i < 4; ++i) {
    xy[i] = und[static_cast<std::size_t>(i)];
    if (!xy[i].allFinite()) return out;
  }
  if (!isProperQuad(xy)) return out;
  Vec3 t;
  Quat q;
  bool ok = method == PoseMethod::kIppe ? solveIppe(xy, tag_size_m, refine_lm, &t, &q)
                                        : solveAprilTag(xy, tag_size_m, &t, &q);
  // Either solver failing numerically on a proper quad is a solver problem, not a bad detection:
  // the other one answers.
  if (!ok) {
    ok = method == PoseMethod::kIppe ? solveAprilTag(xy, tag_size_m, &t, &q)
                                     : solveIppe(xy, tag_size_m, refine_lm, &t, &q);
  }
  if (!ok || !t.allFinite() || !q.coeffs().allFinite() || !(t.z() > 0.0)) return out;
  out.p_c = t;
  out.q_ct = q;
  out.reprojection_error_px = reprojectionErrorPx(corners_px, camera, tag_size_m, t, q);
  out.ok = std::isfinite(out.reprojection_error_px);
  return out;
}

}  // namespace pcvpc::perception
