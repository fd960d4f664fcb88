// Perception through the lenses CAMERA carries (distortion_model, distortion_ext): frames the
// simulator's renderer ray-casts through a barrel plumb-bob lens and a 150° equidistant fisheye
// are measured as accurately as pinhole frames against the views' geometry; the same fisheye
// frames read as plumb-bob put the bearing off by more than 1°; and ViSP's AprilTag image with
// its ground-truth poses, distorted in the test with cv::remap through each lens (OpenCV's own
// undistortPoints for the map), goes through the camera node (a folder and a camera_info file)
// into perception and keeps every tag's translation within 2× + 2 mm of the undistorted image's
// RMS error.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "pcvpc/camera/calibration.hpp"
#include "pcvpc/camera/camera_node.hpp"
#include "pcvpc/camera/frame_source.hpp"
#include "pcvpc/perception/perception_messages.hpp"
#include "pcvpc/perception/synthetic_tag.hpp"
#include "pcvpc/perception/tag_perception.hpp"
#include "pcvpc/sim/renderer.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"
#include "pcvpc/transport/publisher.hpp"

namespace pcvpc::perception {
namespace {

using model::Quat;
using model::Vec2;
using model::Vec3;

const Vec3 kLandmarkW(6.0, 0.0, 3.0);
const Quat kLandmarkQ(0.5, -0.5, 0.5, -0.5);

/// The flights' lenses: plumb-bob k1 = −0.3, k2 = 0.1 at the default intrinsics, and an
/// equidistant lens (k = 0, θ_d = θ) whose image corner is 75° off the axis (150° diagonal).
model::CameraIntrinsics barrelLens() {
  model::CameraIntrinsics k;
  k.distortion = {-0.3, 0.1, 0, 0, 0};
  return k;
}
model::CameraIntrinsics fisheyeLens() {
  model::CameraIntrinsics k;
  k.fx_px = k.fy_px = 400.0 / (75.0 * M_PI / 180.0);
  return model::withLens(k, model::LensModel::kEquidistant, {0, 0, 0, 0, 0, 0, 0, 0});
}

double angleDeg(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

struct LensStats {
  int frames = 0, detected = 0;
  std::vector<double> bearing_deg, distance_pct;
  double max_abs_x = 0.0;
  static double pct(std::vector<double> v, double q) {
    if (v.empty()) return NAN;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))];
  }
  void print(const char* name) const {
    std::printf("%-28s detected %d/%d; bearing err median %.4f max %.4f deg; distance err median "
                "%.3f max %.3f %%; views |x| <= %.2f\n",
                name, detected, frames, pct(bearing_deg, 0.5), pct(bearing_deg, 1.0),
                pct(distance_pct, 0.5), pct(distance_pct, 1.0), max_abs_x);
  }
};

/// Renders the accuracy test's view set through `camera` and runs perception on every frame in
/// which the whole tag is in the image with edges of at least 24 px; `tamper` may change the
/// frame's message first (how a receiver reads the lens).
LensStats measure(const model::CameraIntrinsics& camera,
                  const std::function<void(image_t*)>& tamper = nullptr) {
  sim::SceneRenderer renderer(camera, sim::RenderParams());
  TagPerception perception{PerceptionParams()};
  LensStats st;
  std::uint64_t seed = 0;
  for (const testing::TagView& v : testing::sampleTagViews(2024, 420)) {
    Vec3 p_wc;
    Quat q_wc;
    testing::cameraPoseForView(v, kLandmarkW, kLandmarkQ, &p_wc, &q_wc);
    std::array<Vec2, 4> c;
    if (!renderer.tagInView(p_wc, q_wc, kLandmarkW, kLandmarkQ)) continue;
    if (!renderer.tagCornersPx(p_wc, q_wc, kLandmarkW, kLandmarkQ, &c) ||
        testing::minEdgePx(c) < 24.0)
      continue;
    bool inside = true;
    for (const Vec2& p : c) inside = inside && model::PinholeCamera(camera).inImage(p, 2.0);
    if (!inside) continue;
    sim::RenderOptions opt;
    opt.noise_seed = ++seed;
    image_t f;
    f.utime = static_cast<std::int64_t>(seed) * 33333;
    f.seq = static_cast<std::int64_t>(seed);
    renderer.render(p_wc, q_wc, kLandmarkW, kLandmarkQ, &f, opt);
    if (tamper) tamper(&f);
    ++st.frames;
    st.max_abs_x = std::max(st.max_abs_x, std::abs(v.p_c.x() / v.p_c.z()));
    const TagDetection m = perception.process(*frameOf(f), f.utime);
    if (!m.detected) {
      std::printf("  missed: d %.2f m, s (%.2f, %.2f), edge %.1f px, reason %s\n", v.distance_m,
                  v.p_c.x() / v.p_c.z(), v.p_c.y() / v.p_c.z(), testing::minEdgePx(c),
                  reasonString(m.reason).c_str());
      continue;
    }
    ++st.detected;
    st.bearing_deg.push_back(angleDeg(m.bearing_c, v.p_c));
    st.distance_pct.push_back(100.0 * std::abs(m.distance_m - v.distance_m) / v.distance_m);
  }
  return st;
}

TEST(LensPerception, BarrelAndFisheyeRendersAreMeasuredAsAccuratelyAsPinholeRenders) {
  const LensStats pin = measure(model::CameraIntrinsics());
  pin.print("pinhole");
  for (const auto& [name, lens] : {std::pair<const char*, model::CameraIntrinsics>{
                                       "plumb-bob k1 -0.3, k2 0.1", barrelLens()},
                                   {"equidistant 150 deg", fisheyeLens()}}) {
    const LensStats st = measure(lens);
    st.print(name);
    EXPECT_GT(st.frames, 200) << name;
    EXPECT_GT(st.max_abs_x, 0.8) << name;
    EXPECT_EQ(st.detected, st.frames) << name;
    // The pinhole's own accuracy bounds (perception_accuracy_test) hold through the lens.
    EXPECT_LE(LensStats::pct(st.bearing_deg, 1.0), 0.2) << name;
    EXPECT_LE(LensStats::pct(st.distance_pct, 0.5), 1.5) << name;
    EXPECT_LE(LensStats::pct(st.distance_pct, 1.0), 3.0) << name;
  }
}

TEST(LensPerception, FisheyeFramesReadAsPlumbBobPutTheBearingOffByMoreThanOneDegree) {
  // The receiver that ignores distortion_model sees distortion[5] (zero for the fisheye) as a
  // pinhole; one that takes the four coefficients as plumb-bob k1..k4 sees the same (k = 0).
  const LensStats right = measure(fisheyeLens());
  const LensStats wrong = measure(fisheyeLens(), [](image_t* f) {
    f->distortion_model = image_t::PLUMB_BOB;
    for (int i = 0; i < 5; ++i) f->distortion[i] = i < 4 ? f->distortion_ext[i] : 0.0;
  });
  right.print("equidistant as equidistant");
  wrong.print("equidistant as plumb-bob");
  ASSERT_GT(wrong.detected, 100);
  EXPECT_LE(LensStats::pct(right.bearing_deg, 1.0), 0.2);
  EXPECT_GT(LensStats::pct(wrong.bearing_deg, 1.0), 1.0);
  EXPECT_GT(LensStats::pct(wrong.bearing_deg, 0.9), 1.0);
}

// --- ViSP's AprilTag image with ground truth, distorted in the test ---------------------------

const char* const kVispDir = "/usr/share/visp-images-data/ViSP-images/AprilTag";
// The camera and tag of ViSP's own test of this image (modules/detection/test/testAprilTag.cpp).
constexpr double kVispFx = 615.1674805, kVispFy = 615.1675415, kVispCx = 312.1889954,
                 kVispCy = 243.4373779, kVispTagM = 0.053;

/// Ground-truth tag-centre positions in C by id, from ground_truth_pose.txt (t, θu) [m].
std::map<int, Vec3> vispTruth() {
  std::ifstream in(std::string(kVispDir) + "/ground_truth_pose.txt");
  std::map<int, Vec3> out;
  std::string name;
  double tx, ty, tz, ux, uy, uz;
  while (in >> name >> tx >> ty >> tz >> ux >> uy >> uz) {
    out[std::stoi(name.substr(name.rfind('_') + 1))] = Vec3(tx, ty, tz);
  }
  return out;
}

/// `src` (a pinhole image with ViSP's K) as the camera with K and `lens` sees it: for each pixel
/// of the output, its undistorted normalised coordinates (OpenCV's undistortPoints for the lens,
/// iterated to convergence) projected through ViSP's K into the source, then cv::remap.
cv::Mat distortThrough(const cv::Mat& src, const model::CameraIntrinsics& lens) {
  std::vector<cv::Point2d> px, xy;
  for (int v = 0; v < src.rows; ++v)
    for (int u = 0; u < src.cols; ++u) px.emplace_back(u, v);
  const cv::Matx33d K(lens.fx_px, 0, lens.cx_px, 0, lens.fy_px, lens.cy_px, 0, 0, 1);
  const std::array<double, 8> c = model::lensCoefficients(lens);
  const cv::TermCriteria crit(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-14);
  if (model::lensModelOf(lens) == model::LensModel::kEquidistant) {
    cv::fisheye::undistortPoints(px, xy, K, cv::Vec4d(c[0], c[1], c[2], c[3]), cv::noArray(),
                                 cv::noArray(), crit);
  } else {
    cv::undistortPoints(px, xy, K, cv::Matx<double, 1, 5>(c.data()), cv::noArray(), cv::noArray(),
                        crit);
  }
  cv::Mat map_x(src.size(), CV_32F), map_y(src.size(), CV_32F);
  for (int v = 0, i = 0; v < src.rows; ++v) {
    for (int u = 0; u < src.cols; ++u, ++i) {
      map_x.at<float>(v, u) = static_cast<float>(kVispFx * xy[i].x + kVispCx);
      map_y.at<float>(v, u) = static_cast<float>(kVispFy * xy[i].y + kVispCy);
    }
  }
  cv::Mat out;
  cv::remap(src, out, map_x, map_y, cv::INTER_CUBIC, cv::BORDER_REPLICATE);
  return out;
}

std::string numbers(const double* v, int n) {
  std::ostringstream os;
  os.precision(17);
  for (int i = 0; i < n; ++i) os << (i ? ", " : "") << v[i];
  return os.str();
}

/// A camera_info file (as camera_calibration writes it) for ViSP's K and `lens`.
std::string writeCameraInfo(const std::string& path, const model::CameraIntrinsics& lens) {
  const std::array<double, 8> c = model::lensCoefficients(lens);
  const int n = model::lensModelOf(lens) == model::LensModel::kEquidistant ? 4 : 5;
  std::ofstream f(path);
  f.precision(17);
  f << "image_width: " << lens.width_px << "\nimage_height: " << lens.height_px
    << "\ncamera_name: visp\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [" << lens.fx_px
    << ", 0, " << lens.cx_px << ", 0, " << lens.fy_px << ", " << lens.cy_px
    << ", 0, 0, 1]\ndistortion_model: " << lens.distortion_model
    << "\ndistortion_coefficients:\n  rows: 1\n  cols: " << n << "\n  data: ["
    << numbers(c.data(), n) << "]\n";
  return path;
}

/// The tag-centre translation error per id [m] of the image `img` published by the camera node
/// (a folder holding it, `lens` as its camera_info) and measured by perception.
std::map<int, double> nodeToPerceptionErrors(const cv::Mat& img, const model::CameraIntrinsics& lens,
                                             const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / ("visp_lens_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "frames");
  EXPECT_TRUE(cv::imwrite((dir / "frames" / "000.png").string(), img));
  const camera::CameraCalibration cal =
      camera::loadCalibration(writeCameraInfo((dir / "camera.yaml").string(), lens));
  camera::CameraNode node(
      camera::openFrameSource(camera::SourceRequest{(dir / "frames").string()},
                              camera::ReceiveClock{[] { return 0; }, [] { return 0; }}),
      cal, camera::CameraOptions());
  transport::RecordingPublisher out;
  node.tick(1700000000000000, out);
  EXPECT_EQ(out.records.size(), 1u);
  std::map<int, double> err;
  if (out.records.empty()) return err;
  const auto& r = out.records[0];
  EXPECT_EQ(r.channel, transport::kCamera);
  transport::InputCounters counters;
  const auto msg = transport::decodeChecked<image_t>(
      r.data.data(), static_cast<int>(r.data.size()),
      transport::ReceiverClock(1700000000000000), &counters);
  EXPECT_TRUE(msg) << "dropped by decodeChecked";
  if (!msg) return err;
  PerceptionParams p;
  p.accepted_ids.clear();
  for (int id = 8; id <= 19; ++id) p.accepted_ids.push_back(id);
  p.tag_size_m = kVispTagM;
  TagPerception perception(p);
  const TagDetection d = perception.process(*frameOf(*msg), msg->utime);
  const std::map<int, Vec3> truth = vispTruth();
  for (const TagMeasurement& t : d.tags) {
    const auto it = truth.find(t.tag_id);
    if (it != truth.end()) err[t.tag_id] = (t.p_lc_c - it->second).norm();
  }
  return err;
}

TEST(LensPerception, ViSPsAprilTagImageThroughEachLensKeepsEveryTagNearTheUndistortedAccuracy) {
  const cv::Mat src = cv::imread(std::string(kVispDir) + "/AprilTag.pgm", cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(src.empty()) << "ViSP's images (Debian visp-images-data) are needed: " << kVispDir;
  ASSERT_EQ(src.cols, 640);
  ASSERT_EQ(src.rows, 480);
  const std::map<int, Vec3> truth = vispTruth();
  ASSERT_EQ(truth.size(), 12u);

  model::CameraIntrinsics visp;
  visp.fx_px = kVispFx;
  visp.fy_px = kVispFy;
  visp.cx_px = kVispCx;
  visp.cy_px = kVispCy;
  const std::map<int, double> plain = nodeToPerceptionErrors(src, visp, "pinhole");
  ASSERT_EQ(plain.size(), truth.size()) << "the undistorted image misses tags";
  double sum2 = 0.0;
  for (const auto& [id, e] : plain) sum2 += e * e;
  const double rms = std::sqrt(sum2 / plain.size());
  const double bound = 2.0 * rms + 0.002;
  std::printf("ViSP AprilTag.pgm, undistorted: translation RMS %.2f mm over %zu tags; bound "
              "%.2f mm per tag\n",
              1e3 * rms, plain.size(), 1e3 * bound);

  // The lenses at ViSP's K: the flights' barrel, and an equidistant lens with θ_d = θ (10 % at
  // the image edge, where tan θ = 0.52).
  model::CameraIntrinsics barrel = visp;
  barrel.distortion = {-0.3, 0.1, 0, 0, 0};
  const model::CameraIntrinsics fisheye =
      model::withLens(visp, model::LensModel::kEquidistant, {0, 0, 0, 0, 0, 0, 0, 0});
  for (const auto& [name, lens] : {std::pair<std::string, model::CameraIntrinsics>{"barrel", barrel},
                                   {"equidistant", fisheye}}) {
    SCOPED_TRACE(name);
    const cv::Mat img = distortThrough(src, lens);
    // The lens moved the tags (else the comparison could not fail): the image changed.
    EXPECT_GT(cv::norm(img, src, cv::NORM_L1) / img.total(), 5.0);
    const std::map<int, double> e = nodeToPerceptionErrors(img, lens, name);
    EXPECT_EQ(e.size(), truth.size());
    double worst = 0.0;
    for (const auto& [id, err] : e) {
      EXPECT_LE(err, bound) << "tag " << id;
      worst = std::max(worst, err);
    }
    // Read without its lens (a pinhole with the same K), the distorted image fails the bound.
    const std::map<int, double> wrong = nodeToPerceptionErrors(img, visp, name + "_as_pinhole");
    double worst_wrong = 0.0;
    for (const auto& [id, err] : wrong) worst_wrong = std::max(worst_wrong, err);
    std::printf("  %-12s tags %zu, worst %.2f mm; read as a pinhole: tags %zu, worst %.2f mm\n",
                name.c_str(), e.size(), 1e3 * worst, wrong.size(), 1e3 * worst_wrong);
    EXPECT_GT(worst_wrong, bound);
  }
}

}  // namespace
}  // namespace pcvpc::perception
