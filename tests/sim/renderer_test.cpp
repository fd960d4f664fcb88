// Rendering geometry against independent oracles: the AprilTag detector (corners), OpenCV's
// projectPoints / undistortion, polygon areas and edge positions computed from the pinhole model.
#include <apriltag/apriltag.h>
#include <apriltag/apriltag_pose.h>
#include <apriltag/common/zarray.h>
#include <apriltag/tag36h11.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "pcvpc/params/params.hpp"
#include "pcvpc/sim/renderer.hpp"

namespace pcvpc::sim {
namespace {

const Vec3 kPwl(6.0, 0.0, 3.0);
const Quat kQwl(0.5, -0.5, 0.5, -0.5);

/// Camera pose viewing the tag from distance d [m], from a direction tilted by (alpha, beta) [rad]
/// about y_L and x_L, with the tag centre appearing at normalised image coordinates s and the
/// camera rolled by rho about that bearing.
void viewPose(double d, double alpha, double beta, const Vec2& s, double rho, Vec3* p_wc,
              Quat* q_wc) {
  const Eigen::Matrix3d R_view =
      (Eigen::AngleAxisd(alpha, Vec3::UnitY()) * Eigen::AngleAxisd(beta, Vec3::UnitX())).matrix();
  const Vec3 p_cam_l = R_view * Vec3(0, 0, -d);
  const Vec3 u = (-p_cam_l).normalized();  // camera -> tag in L
  Vec3 x = Vec3::UnitX() - Vec3::UnitX().dot(u) * u;
  x.normalize();
  Eigen::Matrix3d R_lc0;
  R_lc0.col(0) = x;
  R_lc0.col(1) = u.cross(x);
  R_lc0.col(2) = u;
  const Vec3 n = Vec3(s.x(), s.y(), 1.0).normalized();
  const Eigen::Matrix3d R_align = Quat::FromTwoVectors(Vec3::UnitZ(), n).toRotationMatrix();
  const Eigen::Matrix3d R_cl = Eigen::AngleAxisd(rho, n).matrix() * R_align * R_lc0.transpose();
  const Quat q_lc(R_cl.transpose());
  *q_wc = (kQwl * q_lc).normalized();
  *p_wc = kPwl + kQwl * p_cam_l;
}

struct Detection {
  int id;
  std::array<Vec2, 4> p;
};

std::vector<Detection> detect(const std::vector<std::uint8_t>& data, int w, int h) {
  apriltag_family_t* tf = tag36h11_create();
  apriltag_detector_t* td = apriltag_detector_create();
  apriltag_detector_add_family(td, tf);
  td->quad_decimate = 1.0f;
  td->quad_sigma = 0.0f;
  td->refine_edges = 1;
  td->nthreads = 1;
  image_u8_t im{w, h, w, const_cast<std::uint8_t*>(data.data())};
  zarray_t* dets = apriltag_detector_detect(td, &im);
  std::vector<Detection> out;
  for (int i = 0; i < zarray_size(dets); ++i) {
    apriltag_detection_t* det;
    zarray_get(dets, i, &det);
    Detection d{det->id, {}};
    // AprilTag 3.3 reports corners with the top-left pixel's centre at (0.5, 0.5) (see its
    // "(p - 0.5) * decimate + 0.5" rescaling); image_t/OpenCV put it at (0, 0).
    for (int k = 0; k < 4; ++k) d.p[k] = Vec2(det->p[k][0] - 0.5, det->p[k][1] - 0.5);
    out.push_back(d);
  }
  apriltag_detections_destroy(dets);
  apriltag_detector_destroy(td);
  tag36h11_destroy(tf);
  return out;
}

cv::Mat cameraMatrix(const model::CameraIntrinsics& k) {
  return (cv::Mat_<double>(3, 3) << k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1);
}

/// Projects L-frame points with OpenCV (independent of the model module's camera).
std::vector<Vec2> projectCv(const std::vector<Vec3>& pts_l, const Vec3& p_wc, const Quat& q_wc,
                            const model::CameraIntrinsics& k, bool with_distortion) {
  const Quat q_cl = q_wc.conjugate() * kQwl;
  const Vec3 t = q_wc.conjugate() * (kPwl - p_wc);
  const Eigen::Matrix3d R = q_cl.toRotationMatrix();
  cv::Mat Rm(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Rm.at<double>(r, c) = R(r, c);
  cv::Mat rvec;
  cv::Rodrigues(Rm, rvec);
  cv::Mat tvec = (cv::Mat_<double>(3, 1) << t.x(), t.y(), t.z());
  std::vector<cv::Point3d> obj;
  for (const Vec3& p : pts_l) obj.emplace_back(p.x(), p.y(), p.z());
  cv::Mat dist = cv::Mat::zeros(5, 1, CV_64F);
  if (with_distortion) {
    for (int i = 0; i < 5; ++i) dist.at<double>(i) = k.distortion[i];
  }
  std::vector<cv::Point2d> img;
  cv::projectPoints(obj, rvec, tvec, cameraMatrix(k), dist, img);
  std::vector<Vec2> out;
  for (const auto& p : img) out.emplace_back(p.x, p.y);
  return out;
}

struct ViewCase {
  double d, alpha, beta, sx, sy, rho;
};

/// Views at 1.5–14 m spread over the field of view, oblique up to ±35°, rolled; only poses whose
/// gate-free tag (with its white border) lies inside the image with a 12 px margin are kept.
std::vector<ViewCase> viewCases() {
  std::vector<ViewCase> cases;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  const double distances[] = {1.5, 2.0, 3.0, 4.5, 6.0, 8.0, 10.0, 12.0, 14.0};
  model::CameraIntrinsics k;
  for (double d : distances) {
    int kept = 0;
    while (kept < 3) {
      const ViewCase c{
          d, 0.6 * uni(rng), 0.4 * uni(rng), 0.9 * uni(rng), 0.6 * uni(rng), 0.5 * uni(rng)};
      Vec3 p_wc;
      Quat q_wc;
      viewPose(c.d, c.alpha, c.beta, Vec2(c.sx, c.sy), c.rho, &p_wc, &q_wc);
      const auto tl = tagCornersInL(1.25);
      bool inside = true;
      for (const Vec2& px : projectCv({tl.begin(), tl.end()}, p_wc, q_wc, k, false)) {
        inside = inside && px.x() > 12 && px.x() < k.width_px - 13 && px.y() > 12 &&
                 px.y() < k.height_px - 13;
      }
      if (!inside) continue;
      cases.push_back(c);
      ++kept;
    }
  }
  return cases;
}

double cornerRms(const std::array<Vec2, 4>& a, const std::array<Vec2, 4>& b) {
  double s = 0;
  for (int i = 0; i < 4; ++i) s += (a[i] - b[i]).squaredNorm();
  return std::sqrt(s / 4.0);
}

TEST(Renderer, AprilTagCornersMatchProjectedTruthAcrossRangeAndFieldOfView) {
  model::CameraIntrinsics k;
  SceneRenderer r(k);
  double sum_sq = 0.0;
  int n = 0;
  for (const ViewCase& c : viewCases()) {
    Vec3 p_wc;
    Quat q_wc;
    viewPose(c.d, c.alpha, c.beta, Vec2(c.sx, c.sy), c.rho, &p_wc, &q_wc);
    std::array<Vec2, 4> truth;
    ASSERT_TRUE(r.tagCornersPx(p_wc, q_wc, kPwl, kQwl, &truth));
    ASSERT_TRUE(r.tagInView(p_wc, q_wc, kPwl, kQwl)) << "d=" << c.d;
    const image_t img = r.render(p_wc, q_wc, kPwl, kQwl);
    const auto dets = detect(img.data, img.width, img.height);
    ASSERT_EQ(dets.size(), 1u) << "d=" << c.d << " s=(" << c.sx << "," << c.sy << ")";
    EXPECT_EQ(dets[0].id, 0);
    const double rms = cornerRms(dets[0].p, truth);
    EXPECT_LT(rms, 0.5) << "d=" << c.d << " alpha=" << c.alpha << " s=(" << c.sx << "," << c.sy
                        << ")";
    for (int i = 0; i < 4; ++i) sum_sq += (dets[0].p[i] - truth[i]).squaredNorm();
    n += 4;
  }
  const double rms_all = std::sqrt(sum_sq / n);
  RecordProperty("corner_rms_px", std::to_string(rms_all));
  std::printf("corner RMS over %d corners: %.4f px\n", n, rms_all);
  EXPECT_LT(rms_all, 0.25);
}

TEST(Renderer, ProjectedCornersAgreeWithOpenCvProjectPoints) {
  model::CameraIntrinsics k;
  k.distortion = {-0.28, 0.09, 0.0008, -0.0006, -0.012};
  SceneRenderer r(k);
  for (const ViewCase& c : viewCases()) {
    Vec3 p_wc;
    Quat q_wc;
    viewPose(c.d, c.alpha, c.beta, Vec2(c.sx, c.sy), c.rho, &p_wc, &q_wc);
    std::array<Vec2, 4> tag, outer, inner;
    ASSERT_TRUE(r.tagCornersPx(p_wc, q_wc, kPwl, kQwl, &tag));
    ASSERT_TRUE(r.gateCornersPx(p_wc, q_wc, kPwl, kQwl, &outer, &inner));
    const auto tl = tagCornersInL(1.0);
    const auto cv_tag = projectCv({tl.begin(), tl.end()}, p_wc, q_wc, k, true);
    const auto o = squareCornersInL(2.0), in = squareCornersInL(1.6);
    const auto cv_outer = projectCv({o.begin(), o.end()}, p_wc, q_wc, k, true);
    const auto cv_inner = projectCv({in.begin(), in.end()}, p_wc, q_wc, k, true);
    for (int i = 0; i < 4; ++i) {
      EXPECT_LT((tag[i] - cv_tag[i]).norm(), 1e-6);
      EXPECT_LT((outer[i] - cv_outer[i]).norm(), 1e-6);
      EXPECT_LT((inner[i] - cv_inner[i]).norm(), 1e-6);
    }
  }
}

TEST(Renderer, DistortedFramesMatchTruthThroughUndistortion) {
  model::CameraIntrinsics k;
  k.distortion = {-0.28, 0.09, 0.0008, -0.0006, -0.012};  // strong barrel, as a wide-angle lens
  SceneRenderer r(k);
  cv::Mat map1, map2;
  const cv::Mat K = cameraMatrix(k);
  cv::Mat dist(5, 1, CV_64F);
  for (int i = 0; i < 5; ++i) dist.at<double>(i) = k.distortion[i];
  cv::initUndistortRectifyMap(K, dist, cv::Mat(), K, cv::Size(k.width_px, k.height_px), CV_32FC1,
                              map1, map2);
  double sum_sq = 0.0;
  int n = 0;
  for (const ViewCase& c : viewCases()) {
    Vec3 p_wc;
    Quat q_wc;
    // Stay nearer the axis: the undistorted image crops the corners of the field of view.
    viewPose(c.d, c.alpha, c.beta, Vec2(0.7 * c.sx, 0.7 * c.sy), c.rho, &p_wc, &q_wc);
    image_t img = r.render(p_wc, q_wc, kPwl, kQwl);
    cv::Mat src(img.height, img.width, CV_8U, img.data.data());
    cv::Mat und;
    cv::remap(src, und, map1, map2, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    std::vector<std::uint8_t> buf(und.data, und.data + und.total());
    const auto dets = detect(buf, img.width, img.height);
    ASSERT_EQ(dets.size(), 1u) << "d=" << c.d;
    const auto tl = tagCornersInL(1.0);
    const auto pin = projectCv({tl.begin(), tl.end()}, p_wc, q_wc, k, false);
    std::array<Vec2, 4> truth{pin[0], pin[1], pin[2], pin[3]};
    EXPECT_LT(cornerRms(dets[0].p, truth), 0.5) << "d=" << c.d;
    for (int i = 0; i < 4; ++i) sum_sq += (dets[0].p[i] - truth[i]).squaredNorm();
    n += 4;
  }
  std::printf("distorted (via undistortion) corner RMS: %.4f px\n", std::sqrt(sum_sq / n));
  EXPECT_LT(std::sqrt(sum_sq / n), 0.3);
}

double shoelace(const std::vector<Vec2>& p) {
  double a = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec2& u = p[i];
    const Vec2& v = p[(i + 1) % p.size()];
    a += u.x() * v.y() - v.x() * u.y();
  }
  return 0.5 * std::fabs(a);
}

/// With a uniform background, the summed coverage of the gate bars equals the projected area of the
/// outer square minus the inner square (pinhole: straight edges, exact polygons).
TEST(Renderer, GateCoverageEqualsProjectedPolygonArea) {
  model::CameraIntrinsics k;
  RenderParams p;
  p.sky_level_dn = p.ground_level_dn = 200.0;
  p.gate_level_dn = 0.0;
  p.tag_size_m = 0.05;  // a tiny tag: the gate bars dominate
  SceneRenderer r(k, p);
  const ViewCase cases[] = {{5.0, 0.3, 0.1, 0.1, -0.05, 0.2},
                            {9.0, -0.6, 0.2, -0.3, 0.1, -0.4},
                            {4.0, 0.0, 0.0, 0.0, 0.0, 0.0}};
  for (const ViewCase& c : cases) {
    Vec3 p_wc;
    Quat q_wc;
    viewPose(c.d, c.alpha, c.beta, Vec2(c.sx, c.sy), c.rho, &p_wc, &q_wc);
    RenderOptions no_tag;
    const image_t img = r.render(p_wc, q_wc, kPwl, kQwl);
    std::array<Vec2, 4> outer, inner;
    ASSERT_TRUE(r.gateCornersPx(p_wc, q_wc, kPwl, kQwl, &outer, &inner));
    const auto o = squareCornersInL(2.0), in = squareCornersInL(1.6);
    const auto cv_outer = projectCv({o.begin(), o.end()}, p_wc, q_wc, k, false);
    const auto cv_inner = projectCv({in.begin(), in.end()}, p_wc, q_wc, k, false);
    const double area = shoelace(cv_outer) - shoelace(cv_inner);
    // Coverage of dark (gate or tag) matter; subtract the tag's dark area (tiny) from its bitmap.
    double coverage = 0;
    for (std::uint8_t v : img.data) coverage += (200.0 - v) / 200.0;
    const auto tl = tagCornersInL(0.05 * 1.25);
    const auto cv_tag = projectCv({tl.begin(), tl.end()}, p_wc, q_wc, k, false);
    const double tag_area = shoelace(cv_tag);  // bound on the tag's contribution
    EXPECT_NEAR(coverage, area, 0.002 * area + tag_area) << "d=" << c.d;
  }
}

/// Fronto-parallel view: along a row through the left gate bar the coverage profile integrates to
/// the bar's projected width and its centroid to the bar's projected centre (sub-pixel geometry).
TEST(Renderer, GateBarEdgesLandAtProjectedPositionsToSubPixel) {
  model::CameraIntrinsics k;
  RenderParams p;
  p.sky_level_dn = p.ground_level_dn = 200.0;
  p.gate_level_dn = 0.0;
  SceneRenderer r(k, p);
  for (double d : {3.0, 5.3, 8.7}) {
    for (double shift : {0.0, 0.13, 0.37}) {  // lateral shifts move the edges by sub-pixel amounts
      const Vec3 p_wc = kPwl + Vec3(-d, shift, 0.2);
      const Quat q_wc = kQwl;  // level camera facing +x_W
      const image_t img = r.render(p_wc, q_wc, kPwl, kQwl);
      std::array<Vec2, 4> outer, inner;
      ASSERT_TRUE(r.gateCornersPx(p_wc, q_wc, kPwl, kQwl, &outer, &inner));
      const double u_left = outer[0].x(), u_right = inner[0].x();  // left bar [u_left, u_right]
      const int v = static_cast<int>(std::lround(0.5 * (inner[0].y() + inner[3].y())));
      double sum = 0, moment = 0;
      for (int u = static_cast<int>(u_left) - 3; u <= static_cast<int>(u_right) + 3; ++u) {
        const double cov = (200.0 - img.data[v * img.stride + u]) / 200.0;
        sum += cov;
        moment += cov * u;
      }
      // 21 sub-samples quantise each edge's coverage to 1/21 px (error <= 1/42 per edge).
      EXPECT_NEAR(sum, u_right - u_left, 2.0 / 42.0 + 0.01) << "d=" << d;
      EXPECT_NEAR(moment / sum, 0.5 * (u_left + u_right), 1.0 / 42.0 + 0.01) << "d=" << d;
    }
  }
}

TEST(Renderer, HorizonSplitsSkyAndGroundAtTheProjectedHorizon) {
  model::CameraIntrinsics k;
  SceneRenderer r(k);
  RenderOptions no_landmark;
  no_landmark.draw_landmark = false;
  for (double pitch : {0.0, 0.1, -0.2}) {
    // Body pitched nose-down by `pitch` (positive about +y_B): horizon moves up by fy tan(pitch).
    const Quat q_wb(Eigen::AngleAxisd(pitch, Vec3::UnitY()));
    Vec3 p_wc;
    Quat q_wc;
    cameraPoseFromBody(Vec3(0, 0, 3), q_wb, model::CameraMount(), &p_wc, &q_wc);
    const image_t img = r.render(p_wc, q_wc, kPwl, kQwl, no_landmark);
    const double v_horizon = k.cy_px - k.fy_px * std::tan(pitch);
    // Column through the principal point: the number of sky pixels (with partial coverage) is
    // the distance from the top image edge (-0.5) to the horizon.
    const int u = static_cast<int>(k.cx_px);
    double sky = 0;
    for (int v = 0; v < img.height; ++v) {
      sky += (img.data[v * img.stride + u] - 90.0) / (200.0 - 90.0);
    }
    EXPECT_NEAR(sky, v_horizon + 0.5, 0.1) << "pitch=" << pitch;
  }
}

TEST(Renderer, NothingIsDrawnFromBehindTheCamera) {
  model::CameraIntrinsics k;
  SceneRenderer r(k);
  RenderOptions no_landmark;
  no_landmark.draw_landmark = false;
  // Camera 1 m past the tag, facing away from it: the whole gate is behind the camera.
  const Vec3 p_wc = kPwl + Vec3(1.0, 0.1, 0.05);
  const Quat q_wc = kQwl;
  const image_t with = r.render(p_wc, q_wc, kPwl, kQwl);
  const image_t without = r.render(p_wc, q_wc, kPwl, kQwl, no_landmark);
  EXPECT_EQ(with.data, without.data);
  std::array<Vec2, 4> c;
  EXPECT_FALSE(r.tagCornersPx(p_wc, q_wc, kPwl, kQwl, &c));
  EXPECT_FALSE(r.tagInView(p_wc, q_wc, kPwl, kQwl));

  // Camera straddling the gate plane region (0.3 m in front, looking sideways along the plane):
  // half of the gate is behind; only pixels of the front half may differ from the background.
  const Vec3 p2 = kPwl + Vec3(-0.3, 0.0, 0.0);
  const Quat q2 = Quat(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ())) * kQwl;  // facing +y_W
  const image_t a = r.render(p2, q2, kPwl, kQwl);
  const image_t b = r.render(p2, q2, kPwl, kQwl, no_landmark);
  int differ_left = 0, differ_right = 0;
  for (int v = 0; v < a.height; ++v) {
    for (int u = 0; u < a.width; ++u) {
      if (a.data[v * a.stride + u] != b.data[v * b.stride + u]) {
        (u < k.cx_px ? differ_left : differ_right)++;
      }
    }
  }
  // Facing +y_W, the image's left is -x_W side... the gate lies along +x_W -> right half (u > cx).
  EXPECT_GT(differ_right, 100);
  EXPECT_EQ(differ_left, 0);
}

TEST(Renderer, PixelNoiseHasConfiguredSigmaAndFollowsTheSeed) {
  model::CameraIntrinsics k;
  RenderParams p;
  p.noise_sigma_dn = 4.0;
  SceneRenderer r(k, p);
  RenderOptions o;
  o.draw_landmark = false;
  o.noise_seed = 11;
  const Quat q_up = Quat(Eigen::AngleAxisd(-0.9, Vec3::UnitY())) * kQwl;  // pitched up: all sky
  const image_t a = r.render(Vec3(0, 0, 3), q_up, kPwl, kQwl, o);
  const image_t b = r.render(Vec3(0, 0, 3), q_up, kPwl, kQwl, o);
  o.noise_seed = 12;
  const image_t c = r.render(Vec3(0, 0, 3), q_up, kPwl, kQwl, o);
  EXPECT_EQ(a.data, b.data);
  EXPECT_NE(a.data, c.data);
  double s = 0, s2 = 0;
  for (std::uint8_t v : a.data) {
    s += v;
    s2 += (v - 200.0) * (v - 200.0);
  }
  EXPECT_NEAR(s / a.data.size(), 200.0, 0.05);
  // Quantisation adds 1/12 DN² of variance.
  EXPECT_NEAR(std::sqrt(s2 / a.data.size() - 1.0 / 12.0), 4.0, 0.1);
}

TEST(Renderer, ImageFieldsCarryTheIntrinsics) {
  model::CameraIntrinsics k;
  k.width_px = 320;
  k.height_px = 240;
  k.fx_px = k.fy_px = 150.0;
  k.cx_px = 160.2;
  k.cy_px = 119.1;
  k.distortion = {-0.1, 0.01, 0, 0, 0};
  SceneRenderer r(k);
  const image_t img = r.render(Vec3(0, 0, 3), kQwl, kPwl, kQwl);
  EXPECT_EQ(img.width, 320);
  EXPECT_EQ(img.height, 240);
  EXPECT_EQ(img.stride, 320);
  EXPECT_EQ(img.size, 320 * 240);
  EXPECT_EQ(img.format, "mono8");
  EXPECT_EQ(img.cx, 160.2);
  EXPECT_EQ(img.distortion[0], -0.1);
  EXPECT_EQ(static_cast<int>(img.data.size()), img.size);
}

// ------------------------------------------------------------------ several tags and gates

/// L -> W of an upright landmark yawed by `yaw_deg` about z_W from the default (facing -x_W).
Quat uprightYawed(double yaw_deg) {
  return (Quat(Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Vec3::UnitZ())) * kQwl).normalized();
}

SceneObject tagObject(int id, double size_m, const Vec3& p_w, const Quat& q_w) {
  SceneObject o;
  o.p_w = p_w;
  o.q_w = q_w;
  o.tag_id = id;
  o.tag_size_m = size_m;
  return o;
}

SceneObject gateObject(const Vec3& p_w, const Quat& q_w, double inner_m, double outer_m) {
  SceneObject o;
  o.p_w = p_w;
  o.q_w = q_w;
  o.gate_inner_m = inner_m;
  o.gate_outer_m = outer_m;
  return o;
}

/// A level camera at (-2, 0, 3.5) looking along +x_W (the default mount on a level body).
void forwardCamera(Vec3* p_wc, Quat* q_wc) {
  cameraPoseFromBody(Vec3(-2.1, 0.0, 3.45), Quat::Identity(), model::CameraMount(), p_wc, q_wc);
}

struct PosedDetection {
  int id;
  std::array<Vec2, 4> p;  // OpenCV pixel convention
  Vec3 t_apriltag;        // AprilTag's estimate_tag_pose translation, tag in C [m]
  Eigen::Matrix3d R_apriltag;
};

/// Detects tag36h11 (decimation 1) and runs AprilTag's own pose estimate for tags of edge
/// `size_of(id)` with the pinhole intrinsics `k` (its pixel centres are at +0.5).
std::vector<PosedDetection> detectWithPose(const image_t& img, const model::CameraIntrinsics& k,
                                           const std::function<double(int)>& size_of) {
  apriltag_family_t* tf = tag36h11_create();
  apriltag_detector_t* td = apriltag_detector_create();
  apriltag_detector_add_family(td, tf);
  td->quad_decimate = 1.0f;
  td->nthreads = 1;
  image_u8_t im{img.width, img.height, img.stride, const_cast<std::uint8_t*>(img.data.data())};
  zarray_t* dets = apriltag_detector_detect(td, &im);
  std::vector<PosedDetection> out;
  for (int i = 0; i < zarray_size(dets); ++i) {
    apriltag_detection_t* det;
    zarray_get(dets, i, &det);
    PosedDetection d;
    d.id = det->id;
    for (int c = 0; c < 4; ++c) d.p[c] = Vec2(det->p[c][0] - 0.5, det->p[c][1] - 0.5);
    apriltag_detection_info_t info{det,     size_of(det->id), k.fx_px,
                                   k.fy_px, k.cx_px + 0.5,    k.cy_px + 0.5};
    apriltag_pose_t pose{nullptr, nullptr};
    estimate_tag_pose(&info, &pose);
    for (int r = 0; r < 3; ++r) {
      d.t_apriltag[r] = MATD_EL(pose.t, r, 0);
      for (int c = 0; c < 3; ++c) d.R_apriltag(r, c) = MATD_EL(pose.R, r, c);
    }
    std::free(
        pose.R);  // matd_destroy is not exported by Debian's libapriltag; a matd is one malloc
    std::free(pose.t);
    out.push_back(d);
  }
  apriltag_detections_destroy(dets);
  apriltag_detector_destroy(td);
  tag36h11_destroy(tf);
  return out;
}

/// OpenCV's square-tag PnP (IPPE) on corners in AprilTag order (distortion-free camera).
void solvePnpCv(const std::array<Vec2, 4>& px, double size_m, const model::CameraIntrinsics& k,
                Vec3* t, Eigen::Matrix3d* R) {
  std::vector<cv::Point3d> obj;
  for (const Vec3& c : tagCornersInL(size_m)) obj.emplace_back(c.x(), c.y(), c.z());
  std::vector<cv::Point2d> img;
  for (const Vec2& p : px) img.emplace_back(p.x(), p.y());
  cv::Mat rvec, tvec, Rm;
  ASSERT_TRUE(cv::solvePnP(obj, img, cameraMatrix(k), cv::Mat(), rvec, tvec, false,
                           cv::SOLVEPNP_IPPE_SQUARE));
  cv::Rodrigues(rvec, Rm);
  for (int r = 0; r < 3; ++r) {
    (*t)[r] = tvec.at<double>(r);
    for (int c = 0; c < 3; ++c) (*R)(r, c) = Rm.at<double>(r, c);
  }
}

double angleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180.0 / M_PI;
}

TEST(Renderer, EveryTagOfASceneIsDetectedWithItsIdAtItsTruePose) {
  model::CameraIntrinsics k;
  SceneRenderer r(k);
  // Four tags of different ids, sizes, distances (5-10 m) and yaws, two of them on panels above
  // gates, each at least 30 px wide (smaller tags leave their out-of-plane angle ill-conditioned:
  // at 26 px, 0.2 px of corner error already moves it by several degrees).
  const std::vector<SceneObject> tags = {
      tagObject(1, 0.8, Vec3(4.5, 1.6, 4.2), uprightYawed(20.0)),
      tagObject(2, 0.8, Vec3(5.0, -2.0, 3.0), uprightYawed(-30.0)),
      tagObject(3, 0.5, Vec3(3.0, 0.0, 2.5), uprightYawed(10.0)),
      tagObject(4, 1.2, Vec3(7.5, -0.3, 4.8), uprightYawed(25.0)),
  };
  std::vector<SceneObject> scene = tags;
  scene.push_back(gateObject(Vec3(4.5, 1.6, 2.65), uprightYawed(20.0), 1.5, 1.9));
  scene.push_back(gateObject(Vec3(5.0, -2.0, 1.45), uprightYawed(-30.0), 1.5, 1.9));
  Vec3 p_wc;
  Quat q_wc;
  forwardCamera(&p_wc, &q_wc);
  const image_t img = r.render(p_wc, q_wc, scene);
  const auto sizeOf = [&](int id) {
    for (const SceneObject& t : tags) {
      if (t.tag_id == id) return t.tag_size_m;
    }
    return 1.0;
  };
  const auto dets = detectWithPose(img, k, sizeOf);
  ASSERT_EQ(dets.size(), tags.size());
  for (const SceneObject& tag : tags) {
    const auto it = std::find_if(dets.begin(), dets.end(),
                                 [&](const PosedDetection& d) { return d.id == tag.tag_id; });
    ASSERT_NE(it, dets.end()) << "tag " << tag.tag_id;
    ASSERT_TRUE(r.tagInView(p_wc, q_wc, tag.p_w, tag.q_w, tag.tag_size_m));
    std::array<Vec2, 4> truth;
    ASSERT_TRUE(r.tagCornersPx(p_wc, q_wc, tag.p_w, tag.q_w, tag.tag_size_m, &truth));
    EXPECT_LT(cornerRms(it->p, truth), 0.5) << "tag " << tag.tag_id;
    // The true pose of the tag in C, against both PnP solutions of the detected corners.
    const Vec3 t_true = q_wc.conjugate() * (tag.p_w - p_wc);
    const Eigen::Matrix3d R_true = (q_wc.conjugate() * tag.q_w).toRotationMatrix();
    Vec3 t_cv;
    Eigen::Matrix3d R_cv;
    solvePnpCv(it->p, tag.tag_size_m, k, &t_cv, &R_cv);
    const double d = t_true.norm();
    EXPECT_LT((t_cv - t_true).norm(), 0.02 * d) << "tag " << tag.tag_id << " at " << d << " m";
    EXPECT_LT(angleDeg(R_cv, R_true), 5.0) << "tag " << tag.tag_id;
    EXPECT_LT((it->t_apriltag - t_true).norm(), 0.02 * d) << "tag " << tag.tag_id;
    EXPECT_LT(angleDeg(it->R_apriltag, R_true), 5.0) << "tag " << tag.tag_id;
    std::printf(
        "tag %d at %.2f m: corner RMS %.3f px, OpenCV |dt| %.4f m %.2f deg, AprilTag "
        "|dt| %.4f m %.2f deg\n",
        tag.tag_id, d, cornerRms(it->p, truth), (t_cv - t_true).norm(), angleDeg(R_cv, R_true),
        (it->t_apriltag - t_true).norm(), angleDeg(it->R_apriltag, R_true));
  }
}

TEST(Renderer, NearerObjectsCoverFartherOnesWhateverTheListOrder) {
  model::CameraIntrinsics k;
  SceneRenderer r(k);
  Vec3 p_wc;
  Quat q_wc;
  forwardCamera(&p_wc, &q_wc);
  // A near tag (4 m) that hides the left half of a far one (9 m) in the image.
  const SceneObject near_tag = tagObject(5, 0.8, Vec3(2.0, 0.5, 3.45), uprightYawed(0.0));
  const SceneObject far_tag = tagObject(6, 1.2, Vec3(7.0, 0.0, 3.45), uprightYawed(15.0));
  const image_t both = r.render(p_wc, q_wc, std::vector<SceneObject>{near_tag, far_tag});
  const image_t swapped = r.render(p_wc, q_wc, std::vector<SceneObject>{far_tag, near_tag});
  EXPECT_EQ(both.data, swapped.data);  // painter's order by depth, not by list position
  const image_t near_only = r.render(p_wc, q_wc, std::vector<SceneObject>{near_tag});
  const image_t far_only = r.render(p_wc, q_wc, std::vector<SceneObject>{far_tag});
  ASSERT_NE(near_only.data, both.data);  // the far tag shows beside the near one

  // The near tag's board (white border included), projected: pixels well inside it are those of
  // the near tag alone; pixels well outside it are those of the far tag alone.
  std::array<Vec2, 4> board;
  ASSERT_TRUE(r.tagCornersPx(p_wc, q_wc, near_tag.p_w, near_tag.q_w, 1.25 * 0.8, &board));
  // Orientation of the corner order: flip the sign test when the quad is clockwise.
  const double area = (board[1] - board[0]).x() * (board[2] - board[0]).y() -
                      (board[1] - board[0]).y() * (board[2] - board[0]).x();
  const double sgn = area > 0 ? 1.0 : -1.0;
  const auto insideSigned = [&](const Vec2& p, double margin) {
    for (int i = 0; i < 4; ++i) {
      const Vec2 a = board[i], b = board[(i + 1) % 4];
      const Vec2 e = (b - a).normalized();
      const double cross = sgn * (e.x() * (p.y() - a.y()) - e.y() * (p.x() - a.x()));
      if (cross < margin) return false;
    }
    return true;
  };
  int covered = 0, overlap = 0, beside = 0;
  for (int v = 0; v < both.height; ++v) {
    for (int u = 0; u < both.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * both.width + u;
      const Vec2 p(u, v);
      if (insideSigned(p, 1.5)) {
        EXPECT_EQ(both.data[i], near_only.data[i]) << u << "," << v;
        ++covered;
        overlap += far_only.data[i] != near_only.data[i] ? 1 : 0;
      } else if (!insideSigned(p, -1.5)) {
        EXPECT_EQ(both.data[i], far_only.data[i]) << u << "," << v;
        beside += far_only.data[i] != near_only.data[i] ? 1 : 0;
      }
    }
  }
  EXPECT_GT(covered, 1000);
  EXPECT_GT(overlap, 500);  // the far tag really lies behind the near one there
  EXPECT_GT(beside, 500);   // and shows beside it
  // The near tag is found at its true corners; the half-hidden far one is not decoded.
  const auto dets = detect(both.data, both.width, both.height);
  ASSERT_EQ(dets.size(), 1u);
  EXPECT_EQ(dets[0].id, 5);
  std::array<Vec2, 4> truth;
  ASSERT_TRUE(r.tagCornersPx(p_wc, q_wc, near_tag.p_w, near_tag.q_w, 0.8, &truth));
  EXPECT_LT(cornerRms(dets[0].p, truth), 0.5);
}

TEST(Renderer, GateFrameBarsLieBetweenInnerAndOuterEdges) {
  // A gate without a tag, seen head-on: along the image row through its centre, pixels between
  // the projected outer and inner edges are bars (gate level), inside the opening the sky shows.
  model::CameraIntrinsics k;
  RenderParams rp;
  SceneRenderer r(k, rp);
  Vec3 p_wc;
  Quat q_wc;
  forwardCamera(&p_wc, &q_wc);
  // Its centre 0.3 m above the camera: the row through it is sky outside the bars.
  const SceneObject gate = gateObject(Vec3(4.0, 0.0, p_wc.z() + 0.3), kQwl, 1.5, 1.9);
  const image_t img = r.render(p_wc, q_wc, std::vector<SceneObject>{gate});
  const Vec3 c = q_wc.conjugate() * (gate.p_w - p_wc);
  const double v = k.cy_px + k.fy_px * c.y() / c.z();
  const double u0 = k.cx_px + k.fx_px * c.x() / c.z();
  const double px_per_m = k.fx_px / c.z();
  const int row = static_cast<int>(std::lround(v));
  const auto at = [&](double u) {
    return img
        .data[static_cast<std::size_t>(row) * img.width + static_cast<std::size_t>(std::lround(u))];
  };
  const double bar_mid = 0.5 * (0.75 + 0.95) * px_per_m;
  EXPECT_NEAR(at(u0 - bar_mid), rp.gate_level_dn, 1.0);
  EXPECT_NEAR(at(u0 + bar_mid), rp.gate_level_dn, 1.0);
  EXPECT_NEAR(at(u0), rp.sky_level_dn, 1.0);  // the row is just above the horizon: sky
  EXPECT_NEAR(at(u0 - 0.6 * px_per_m), rp.sky_level_dn, 1.0);
  EXPECT_NEAR(at(u0 + 1.1 * px_per_m), rp.sky_level_dn, 1.0);
}

TEST(Renderer, InvalidParamsAreRejectedWithTheKey) {
  EXPECT_THROW(params::loadParamsFromString<RenderParams>("gate_bar_m: 1.5\n"),
               params::ConfigError);
  EXPECT_THROW(params::loadParamsFromString<RenderParams>("tag_family: tag99h1\n"),
               params::ConfigError);
  RenderParams p;
  p.tag_id = 100000;
  EXPECT_THROW(SceneRenderer(model::CameraIntrinsics(), p), std::invalid_argument);
  SceneRenderer ok;
  EXPECT_THROW(ok.loadTag(587), std::invalid_argument);  // tag36h11 has ids 0..586
  EXPECT_NO_THROW(ok.loadTag(586));
  try {
    params::loadParamsFromString<RenderParams>("noise_sigma_dn: -1\n", "render.yaml");
    FAIL();
  } catch (const params::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("noise_sigma_dn"), std::string::npos);
  }
}

}  // namespace
}  // namespace pcvpc::sim
