// Accuracy of detection + PnP on frames rendered by the simulator's renderer (the stack's own
// camera model), over distances 1.5–14 m, bearings across the field of view, roll up to 60° and
// tilts up to 40°; every view keeps the whole tag inside the image with edges of at least 24 px.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "pcvpc/perception/perception_messages.hpp"
#include "pcvpc/perception/synthetic_tag.hpp"
#include "pcvpc/perception/tag_perception.hpp"
#include "pcvpc/sim/renderer.hpp"

namespace pcvpc::perception {
namespace {

using model::Quat;
using model::Vec2;
using model::Vec3;

const Vec3 kLandmarkW(6.0, 0.0, 3.0);
const Quat kLandmarkQ(0.5, -0.5, 0.5, -0.5);

struct Stats {
  int frames = 0;
  int detected = 0;
  std::vector<double> bearing_deg, distance_pct, method_gap_pct;
  double max_abs_roll_deg = 0, max_abs_x = 0, min_d = 1e9, max_d = 0;

  static double pct(std::vector<double> v, double q) {
    if (v.empty()) return NAN;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))];
  }
  static double max(const std::vector<double>& v) {
    return v.empty() ? NAN : *std::max_element(v.begin(), v.end());
  }
  double rate() const { return frames > 0 ? double(detected) / frames : 0.0; }
  void print(const std::string& name) const {
    std::printf(
        "%-12s detected %d/%d (%.1f %%); bearing err median %.4f max %.4f deg; distance err median "
        "%.3f max %.3f %%; |IPPE - AprilTag| distance max %.3f %%  [views: d %.1f..%.1f m, "
        "|x| <= %.2f, |roll| <= %.0f deg]\n",
        name.c_str(), detected, frames, 100.0 * rate(), pct(bearing_deg, 0.5), max(bearing_deg),
        pct(distance_pct, 0.5), max(distance_pct), max(method_gap_pct), min_d, max_d, max_abs_x,
        max_abs_roll_deg);
  }
};

/// Renders the view set with `camera`/`render` and runs the default perception (IPPE) and the
/// AprilTag-pose variant on every frame.
Stats evaluate(const model::CameraIntrinsics& camera, const sim::RenderParams& render) {
  sim::SceneRenderer renderer(camera, render);
  TagPerception ippe{PerceptionParams()};
  PerceptionParams pa;
  pa.pose_method = "apriltag";
  TagPerception apriltag(pa);
  Stats st;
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
    sim::RenderOptions opt;
    opt.noise_seed = ++seed;
    image_t f;
    f.utime = static_cast<std::int64_t>(seed) * 33333;
    f.seq = static_cast<std::int64_t>(seed);
    renderer.render(p_wc, q_wc, kLandmarkW, kLandmarkQ, &f, opt);
    ++st.frames;
    st.min_d = std::min(st.min_d, v.distance_m);
    st.max_d = std::max(st.max_d, v.distance_m);
    st.max_abs_x = std::max(st.max_abs_x, std::abs(v.p_c.x() / v.p_c.z()));
    st.max_abs_roll_deg = std::max(st.max_abs_roll_deg, std::abs(v.roll_rad) * 180.0 / M_PI);
    const ImageFrame view = *frameOf(f);
    const TagDetection m = ippe.process(view, f.utime);
    EXPECT_EQ(m.utime, f.utime);
    EXPECT_EQ(m.image_seq, f.seq);
    if (!m.detected) {
      std::printf("  missed: d %.2f m, edge %.1f px, reason %s\n", v.distance_m,
                  testing::minEdgePx(c), reasonString(m.reason).c_str());
      continue;
    }
    ++st.detected;
    const Vec3& b = m.bearing_c;
    st.bearing_deg.push_back(std::atan2(b.cross(v.p_c).norm(), b.dot(v.p_c)) * 180.0 / M_PI);
    st.distance_pct.push_back(100.0 * std::abs(m.distance_m - v.distance_m) / v.distance_m);
    const TagDetection a = apriltag.process(view, f.utime);
    EXPECT_TRUE(a.detected) << "AprilTag pose rejected a frame IPPE accepted: "
                            << reasonString(a.reason);
    if (a.detected)
      st.method_gap_pct.push_back(100.0 * std::abs(a.distance_m - m.distance_m) / m.distance_m);
  }
  return st;
}

void expectCoverage(const Stats& st) {
  EXPECT_GT(st.frames, 250);
  EXPECT_LT(st.min_d, 2.0);
  EXPECT_GT(st.max_d, 10.0);
  EXPECT_GT(st.max_abs_x, 0.9);
  EXPECT_GT(st.max_abs_roll_deg, 55.0);
}

void expectAccurate(const Stats& st) {
  EXPECT_EQ(st.detected, st.frames);  // 100 %
  EXPECT_LE(Stats::max(st.bearing_deg), 0.2);
  EXPECT_LE(Stats::pct(st.distance_pct, 0.5), 1.5);
  EXPECT_LE(Stats::max(st.distance_pct), 3.0);
  EXPECT_LE(Stats::max(st.method_gap_pct), 1.0);
}

TEST(PerceptionAccuracy, NoiseFreeRendersAreDetectedAndMeasuredAccurately) {
  const Stats st = evaluate(model::CameraIntrinsics(), sim::RenderParams());
  st.print("noise-free");
  expectCoverage(st);
  expectAccurate(st);
}

TEST(PerceptionAccuracy, DistortedRendersKeepTheAccuracyThroughUndistortion) {
  model::CameraIntrinsics k;
  k.distortion = {-0.28, 0.07, 0.0005, -0.0003, 0.0};  // strong wide-angle barrel
  const Stats st = evaluate(k, sim::RenderParams());
  st.print("distorted");
  expectCoverage(st);
  expectAccurate(st);
}

TEST(PerceptionAccuracy, NoisyBlurredRendersAreStillDetected) {
  sim::RenderParams rp;
  rp.noise_sigma_dn = 4.0;
  rp.blur_sigma_px = 0.8;
  const Stats st = evaluate(model::CameraIntrinsics(), rp);
  st.print("noise+blur");
  expectCoverage(st);
  EXPECT_GE(st.rate(), 0.95);
  // Reported above; loose bounds so that a gross regression still fails.
  EXPECT_LE(Stats::pct(st.distance_pct, 0.5), 1.5);
  EXPECT_LE(Stats::max(st.bearing_deg), 0.5);
  EXPECT_LE(Stats::max(st.method_gap_pct), 1.0);
}

TEST(PerceptionAccuracy, DimLowContrastRendersAreStillDetected) {
  // Exposure gain 0.3: black/white contrast 66 DN instead of 220, just above
  // quad_min_white_black_diff = 50 (the setting that keeps noisy frames fast).
  sim::RenderParams rp;
  rp.exposure_gain = 0.3;
  rp.noise_sigma_dn = 2.0;
  rp.blur_sigma_px = 0.5;
  const Stats st = evaluate(model::CameraIntrinsics(), rp);
  st.print("dim");
  EXPECT_GE(st.rate(), 0.95);
  EXPECT_LE(Stats::pct(st.distance_pct, 0.5), 1.5);
}

TEST(PerceptionAccuracy, HeavyNoiseAndBlurWithDistortion) {
  model::CameraIntrinsics k;
  k.distortion = {-0.28, 0.07, 0.0005, -0.0003, 0.0};
  sim::RenderParams rp;
  rp.noise_sigma_dn = 8.0;
  rp.blur_sigma_px = 1.5;
  const Stats st = evaluate(k, rp);
  st.print("heavy+dist");
  // Beyond the specified conditions (σ = 8 DN, 1.5 px blur, strong distortion): reported, with
  // bounds that catch a gross regression. The two PnP methods differ by up to ≈1.5 % here on
  // small, tilted tags, where four noisy corners constrain the distance weakly.
  EXPECT_GE(st.rate(), 0.95);
  EXPECT_LE(Stats::pct(st.distance_pct, 0.5), 1.5);
  EXPECT_LE(Stats::max(st.distance_pct), 3.0);
  EXPECT_LE(Stats::max(st.method_gap_pct), 2.5);
}

}  // namespace
}  // namespace pcvpc::perception
