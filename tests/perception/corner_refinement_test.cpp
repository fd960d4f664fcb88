// Corner refinement: straight-edge fits in undistorted coordinates recover the true corners.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "pcvpc/perception/corner_refinement.hpp"
#include "pcvpc/perception/perception_messages.hpp"
#include "pcvpc/perception/synthetic_tag.hpp"
#include "pcvpc/perception/tag_perception.hpp"

namespace pcvpc::perception {
namespace {

using model::Vec2;
using model::Vec3;

GrayView viewOf(const image_t& f) { return GrayView{f.data.data(), f.width, f.height, f.stride}; }

double meanCornerError(const std::array<Vec2, 4>& a, const std::array<Vec2, 4>& b) {
  double e = 0.0;
  for (int i = 0; i < 4; ++i) e += 0.25 * (a[i] - b[i]).norm();
  return e;
}

TEST(CornerRefinement, RecoversCornersOfACurvedBorderUnderStrongDistortion) {
  // A large tag near the image corner of a strongly distorted (barrel) camera: its border is
  // visibly curved. Start from corners off by up to 3 px and expect the true ones back.
  testing::SyntheticTagScene s;
  s.camera.distortion = {-0.28, 0.07, 0.0005, -0.0003, 0.0};
  s.p_c = Vec3(-2.0, 1.3, 2.6);
  s.q_ct = testing::facingCameraQuat(s.p_c, 0.3, 0.4);
  const image_t f = testing::renderSyntheticTag(s);
  std::array<Vec2, 4> truth;
  ASSERT_TRUE(testing::trueCornersPx(s, &truth));
  const model::PinholeCamera cam(s.camera);
  for (const Vec2& c : truth) ASSERT_TRUE(cam.inImage(c, 2.0));
  // The border really is curved here: the midpoint of an edge is off the chord by > 1 px.
  const Vec2 mid_xy = 0.5 * (cam.pixelToNormalised(truth[0]) + cam.pixelToNormalised(truth[1]));
  EXPECT_GT((cam.normalisedToPixel(mid_xy) - 0.5 * (truth[0] + truth[1])).norm(), 1.0);

  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int trial = 0; trial < 10; ++trial) {
    std::array<Vec2, 4> start = truth;
    for (Vec2& c : start) c += Vec2(u(rng), u(rng));
    const CornerRefinementResult r = refineCornersUndistorted(viewOf(f), cam, start, 8);
    ASSERT_TRUE(r.ok) << "trial " << trial;
    EXPECT_LT(meanCornerError(r.corners_px, truth), 0.05) << "trial " << trial;
    for (int i = 0; i < 4; ++i) {
      EXPECT_LT((cam.normalisedToPixel(r.corners_xy[i]) - r.corners_px[i]).norm(), 1e-9);
    }
    EXPECT_LT(r.edge_rms_px, 0.1);
  }
}

TEST(CornerRefinement, ImprovesOnAprilTagsCornersOnSharpFrames) {
  // Same frames with refinement off (AprilTag's own corners) and on.
  PerceptionParams off, on;
  off.refine_corners = "off";
  on.refine_corners = "always";
  TagPerception p_off(off), p_on(on);
  std::vector<double> e_off, e_on;
  for (const testing::TagView& v :
       testing::sampleTagViews(17, 30, {2.0, 9.0, 0.8, 0.6, 1.0, 0.6})) {
    testing::SyntheticTagScene s;
    s.p_c = v.p_c;
    s.q_ct = v.q_ct;
    std::array<Vec2, 4> truth;
    if (!testing::trueCornersPx(s, &truth) || testing::minEdgePx(truth) < 24.0) continue;
    const image_t f = testing::renderSyntheticTag(s);
    const ImageFrame view = *frameOf(f);
    const TagDetection a = p_off.process(view, 0), b = p_on.process(view, 0);
    ASSERT_TRUE(a.detected && b.detected);
    e_off.push_back(meanCornerError(a.corners_px, truth));
    e_on.push_back(meanCornerError(b.corners_px, truth));
  }
  ASSERT_GT(e_on.size(), 20u);
  std::sort(e_off.begin(), e_off.end());
  std::sort(e_on.begin(), e_on.end());
  const double med_off = e_off[e_off.size() / 2], med_on = e_on[e_on.size() / 2];
  std::printf("median corner error: AprilTag %.3f px, refined %.3f px\n", med_off, med_on);
  EXPECT_LT(med_on, 0.04);
  EXPECT_LT(med_on, 0.6 * med_off);
}

TEST(CornerRefinement, GivesUpWithoutEdges) {
  image_t f;
  f.width = f.height = f.stride = 64;
  f.data.assign(64 * 64, 128);
  const model::PinholeCamera cam;
  const std::array<Vec2, 4> c{Vec2(10, 50), Vec2(50, 50), Vec2(50, 10), Vec2(10, 10)};
  EXPECT_FALSE(refineCornersUndistorted(viewOf(f), cam, c, 8).ok);
  EXPECT_FALSE(refineCornersUndistorted(GrayView{}, cam, c, 8).ok);
}

}  // namespace
}  // namespace pcvpc::perception
