// Several tags in one frame (rendered by the simulator's renderer): every accepted id is measured
// with its own size, the target fills the top-level feature, foreign ids are rejected and counted,
// and the TAG message carries them all.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "pcvpc/perception/perception_messages.hpp"
#include "pcvpc/perception/tag_perception.hpp"
#include "pcvpc/sim/renderer.hpp"
#include "pcvpc/transport/hygiene.hpp"

namespace pcvpc::perception {
namespace {

using model::Quat;
using model::Vec3;
using sim::SceneObject;

const Quat kUpright(0.5, -0.5, 0.5, -0.5);  // L -> W: upright, facing -x_W

SceneObject tagAt(int id, double size_m, const Vec3& p_w, double yaw_deg) {
  SceneObject o;
  o.p_w = p_w;
  o.q_w = (Quat(Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Vec3::UnitZ())) * kUpright).normalized();
  o.tag_id = id;
  o.tag_size_m = size_m;
  return o;
}

/// Four accepted tags of three sizes and one tag (id 9) that is not the landmark's.
std::vector<SceneObject> scene() {
  return {tagAt(1, 0.8, Vec3(6.0, 2.0, 4.0), 20.0), tagAt(2, 0.8, Vec3(7.0, -2.5, 3.0), -30.0),
          tagAt(3, 0.5, Vec3(3.0, 0.6, 2.6), 10.0), tagAt(4, 1.0, Vec3(9.0, 0.0, 5.0), 0.0),
          tagAt(9, 0.8, Vec3(5.0, -0.6, 1.8), 0.0)};
}

struct View {
  Vec3 p_wc;
  Quat q_wc;
};

View forwardView() {
  View v;
  sim::cameraPoseFromBody(Vec3(-2.1, 0.0, 3.45), Quat::Identity(), model::CameraMount(), &v.p_wc,
                          &v.q_wc);
  return v;
}

PerceptionParams fourTags() {
  PerceptionParams p;
  p.accepted_ids = {2, 1, 3, 4};
  p.tag_sizes_m = {0.8, 0.8, 0.5, 1.0};
  return p;
}

TagDetection processScene(TagPerception& tp, const std::vector<SceneObject>& objects,
                          const View& v) {
  sim::SceneRenderer r;
  const image_t img = r.render(v.p_wc, v.q_wc, objects);
  return tp.process(*frameOf(img), 0);
}

TEST(MultiTag, EveryAcceptedTagIsMeasuredWithItsOwnSizeAndTheTargetIsTheFeature) {
  TagPerception tp(fourTags());
  const View v = forwardView();
  const std::vector<SceneObject> objects = scene();
  const TagDetection d = processScene(tp, objects, v);
  ASSERT_TRUE(d.detected) << reasonString(d.reason);
  EXPECT_EQ(d.tag_id, 2);  // the first accepted id (target_id -1)
  ASSERT_EQ(d.tags.size(), 4u);
  for (std::size_t i = 0; i < d.tags.size(); ++i) {
    const TagMeasurement& m = d.tags[i];
    EXPECT_EQ(m.tag_id, static_cast<int>(i) + 1);  // ascending ids, the foreign 9 absent
    const SceneObject& truth = objects[i];
    // The tag's centre and orientation in C from the renderer's geometry.
    const Vec3 p_c = v.q_wc.conjugate() * (truth.p_w - v.p_wc);
    const Quat q_ct = v.q_wc.conjugate() * truth.q_w;
    EXPECT_NEAR(m.distance_m, p_c.norm(), 0.01 * p_c.norm()) << "tag " << m.tag_id;
    EXPECT_LT(std::acos(std::min(1.0, m.bearing_c.dot(p_c.normalized()))) * 180.0 / M_PI, 0.1)
        << "tag " << m.tag_id;
    EXPECT_LT(m.q_ct.angularDistance(q_ct) * 180.0 / M_PI, 5.0) << "tag " << m.tag_id;
    EXPECT_LT((m.q_cl * Vec3::UnitZ() - m.bearing_c).norm(), 1e-9);
  }
  // The top level is tag 2's measurement.
  EXPECT_EQ(d.distance_m, d.tags[1].distance_m);
  EXPECT_EQ(d.p_lc_c, d.tags[1].p_lc_c);
  EXPECT_EQ(d.q_ct.coeffs(), d.tags[1].q_ct.coeffs());
  EXPECT_EQ(d.center_px, d.tags[1].center_px);
  EXPECT_EQ(tp.wrongIdTags(), 1);  // tag 9

  // The same tags with one size for all: tag 3 (0.5 m) and 4 (1.0 m) come out at the wrong range,
  // in proportion to the size error (what the per-id sizes are for).
  PerceptionParams one_size = fourTags();
  one_size.tag_sizes_m.clear();
  one_size.tag_size_m = 0.8;
  TagPerception tp1(one_size);
  const TagDetection d1 = processScene(tp1, objects, v);
  ASSERT_EQ(d1.tags.size(), 4u);
  EXPECT_NEAR(d1.tags[2].distance_m / d.tags[2].distance_m, 0.8 / 0.5, 0.01);
  EXPECT_NEAR(d1.tags[3].distance_m / d.tags[3].distance_m, 0.8 / 1.0, 0.01);
}

TEST(MultiTag, ATargetOutOfViewLeavesTheOthersListedAndSaysOtherTag) {
  PerceptionParams p = fourTags();
  p.target_id = 4;
  TagPerception tp(p);
  std::vector<SceneObject> without4 = scene();
  without4.erase(without4.begin() + 3);
  const TagDetection d = processScene(tp, without4, forwardView());
  EXPECT_FALSE(d.detected);
  EXPECT_EQ(d.reason, TagRejection::kOtherTag);
  EXPECT_EQ(d.tag_id, -1);
  EXPECT_EQ(d.distance_m, 0.0);
  ASSERT_EQ(d.tags.size(), 3u);
  EXPECT_EQ(d.tags[0].tag_id, 1);
  EXPECT_EQ(d.tags[2].tag_id, 3);
  // On the wire: the top level says not detected, tags[] has the three, every number finite.
  const tag_detection_t m = toMessage(d);
  EXPECT_EQ(m.reason, "other_tag");
  EXPECT_EQ(m.num_tags, 3);
  EXPECT_TRUE(transport::allFinite(m));
  // With the target in view again it is the feature.
  const TagDetection back = processScene(tp, scene(), forwardView());
  ASSERT_TRUE(back.detected);
  EXPECT_EQ(back.tag_id, 4);
  EXPECT_EQ(back.p_lc_c, back.tags[3].p_lc_c);
}

TEST(MultiTag, OnlyForeignIdsAreWrongIdAndCounted) {
  TagPerception tp(fourTags());
  const TagDetection d = processScene(tp, {scene()[4]}, forwardView());
  EXPECT_FALSE(d.detected);
  EXPECT_EQ(d.reason, TagRejection::kWrongId);
  EXPECT_TRUE(d.tags.empty());
  EXPECT_EQ(tp.wrongIdTags(), 1);
  EXPECT_EQ(tp.reasonCounts().at(TagRejection::kWrongId), 1);
}

}  // namespace
}  // namespace pcvpc::perception
