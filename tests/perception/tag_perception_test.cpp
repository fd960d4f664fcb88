// The perception logic on synthetic frames: the feature it reports and every way a frame can fail.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "pcvpc/model/bearing.hpp"
#include "pcvpc/perception/perception_messages.hpp"
#include "pcvpc/perception/synthetic_tag.hpp"
#include "pcvpc/perception/tag_perception.hpp"
#include "pcvpc/transport/hygiene.hpp"

namespace pcvpc::perception {
namespace {

using model::Quat;
using model::Vec2;
using model::Vec3;

double angleDeg(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}
Vec3 bearingOf(const TagDetection& m) { return m.bearing_c; }
/// Every numeric field finite, judged on the TAG message the node would publish.
bool allFinite(const TagDetection& m) { return transport::allFinite(toMessage(m)); }
/// The frames come from the renderer as CAMERA messages; the library sees a view of them.
TagDetection process(TagPerception& tp, const image_t& f, std::int64_t processed_utime) {
  const std::optional<ImageFrame> view = frameOf(f);
  EXPECT_TRUE(view.has_value());
  return view ? tp.process(*view, processed_utime) : TagDetection{};
}

testing::SyntheticTagScene sceneAt(const Vec3& p_c, double tilt, double roll) {
  testing::SyntheticTagScene s;
  s.p_c = p_c;
  s.q_ct = testing::facingCameraQuat(p_c, tilt, roll);
  s.utime = 123456789;
  s.seq = 42;
  return s;
}

TEST(TagPerception, ReportsTheFeatureFromThePnpTranslation) {
  TagPerception tp{PerceptionParams()};
  const testing::SyntheticTagScene s = sceneAt(Vec3(0.9, -0.4, 5.0), 0.3, 0.5);
  const TagDetection m = process(tp, testing::renderSyntheticTag(s), 123470000);
  ASSERT_TRUE(m.detected) << reasonString(m.reason);
  EXPECT_EQ(m.reason, TagRejection::kNone);
  EXPECT_EQ(m.tag_id, 0);
  EXPECT_EQ(m.utime, 123456789);
  EXPECT_EQ(m.image_seq, 42);
  EXPECT_EQ(m.processed_utime, 123470000);
  // Distance and bearing against the scene geometry.
  EXPECT_NEAR(m.distance_m, s.p_c.norm(), 0.005 * s.p_c.norm());
  EXPECT_LT(angleDeg(bearingOf(m), s.p_c), 0.05);
  // Internal consistency of the message: bearing = p_c / |p_c|, distance = |p_c|,
  // q_cl ⊙ e_z = bearing with the minimal rotation (axis ⟂ e_z, the paper's θ(a, b)).
  const Vec3& p_c = m.p_lc_c;
  EXPECT_NEAR(m.distance_m, p_c.norm(), 1e-12);
  EXPECT_LT((bearingOf(m) - p_c.normalized()).norm(), 1e-12);
  const Quat& q_cl = m.q_cl;
  EXPECT_NEAR(q_cl.norm(), 1.0, 1e-12);
  EXPECT_LT((q_cl * Vec3::UnitZ() - bearingOf(m)).norm(), 1e-12);
  EXPECT_NEAR(q_cl.z(), 0.0, 1e-12);
  EXPECT_GT(q_cl.w(), 0.0);
  // Orientation of the tag.
  EXPECT_LT(m.q_ct.angularDistance(s.q_ct) * 180.0 / M_PI, 1.0);
  // Corners and centre in OpenCV's pixel convention (0.5 px off would fail).
  std::array<Vec2, 4> truth;
  ASSERT_TRUE(testing::trueCornersPx(s, &truth));
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT((m.corners_px[i] - truth[i]).norm(), 0.1) << i;
  }
  Vec2 centre;
  ASSERT_TRUE(model::PinholeCamera(s.camera).project(s.p_c, &centre));
  EXPECT_LT((m.center_px - centre).norm(), 0.1);
  EXPECT_LT(m.reprojection_error_px, 0.2);
  EXPECT_GT(m.decision_margin, 100.0);
  EXPECT_EQ(m.hamming, 0);
  EXPECT_TRUE(allFinite(m));
  EXPECT_EQ(tp.counters().received, 1);
  EXPECT_EQ(tp.reasonCounts().at(TagRejection::kNone), 1);
}

TEST(TagPerception, BearingIsTheTagCentreNotTheCornerAverage) {
  // A close, strongly tilted tag: perspective moves the image of its centre away from the average
  // of its corners. The reported bearing must be the centre's.
  TagPerception tp{PerceptionParams()};
  const testing::SyntheticTagScene s = sceneAt(Vec3(0.6, 0.2, 1.6), 1.0, 0.2);
  const TagDetection m = process(tp, testing::renderSyntheticTag(s), 0);
  ASSERT_TRUE(m.detected) << reasonString(m.reason);
  const model::PinholeCamera cam(s.camera);
  Vec2 mean_px = Vec2::Zero();
  for (const Vec2& c : m.corners_px) mean_px += 0.25 * c;
  const double avg_err = angleDeg(cam.unproject(mean_px), s.p_c);
  EXPECT_GT(avg_err, 0.5);  // the naive estimate would be visibly wrong here
  EXPECT_LT(angleDeg(bearingOf(m), s.p_c), 0.05);
}

TEST(TagPerception, WorksWithTheFramesOwnIntrinsicsAndStride) {
  // Different focal length, principal point and a padded stride: the result must follow the
  // frame's own camera, and the padding must not matter.
  testing::SyntheticTagScene s = sceneAt(Vec3(-0.5, 0.3, 4.0), -0.2, 0.3);
  s.camera.fx_px = 400.0;
  s.camera.fy_px = 410.0;
  s.camera.cx_px = 300.0;
  s.camera.cy_px = 250.0;
  s.camera.distortion = {-0.1, 0.01, 0.0, 0.0, 0.0};
  const image_t compact = testing::renderSyntheticTag(s);
  image_t padded = compact;
  padded.stride = compact.width + 37;
  padded.size = padded.stride * padded.height;
  padded.data.assign(static_cast<std::size_t>(padded.size), 255);
  for (int v = 0; v < compact.height; ++v) {
    std::copy_n(compact.data.begin() + v * compact.stride, compact.width,
                padded.data.begin() + v * padded.stride);
  }
  TagPerception tp{PerceptionParams()};
  const TagDetection a = process(tp, compact, 0);
  const TagDetection b = process(tp, padded, 0);
  ASSERT_TRUE(a.detected && b.detected);
  EXPECT_NEAR(a.distance_m, s.p_c.norm(), 0.005 * s.p_c.norm());
  EXPECT_LT(angleDeg(bearingOf(a), s.p_c), 0.05);
  EXPECT_DOUBLE_EQ(a.distance_m, b.distance_m);
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(a.corners_px[i].x(), b.corners_px[i].x());
}

TEST(TagPerception, FrameWithoutATagIsAnsweredNoTag) {
  TagPerception tp{PerceptionParams()};
  testing::SyntheticTagScene s = sceneAt(Vec3(0, 0, -5), 0, 0);  // behind the camera: not drawn
  const TagDetection m = process(tp, testing::renderSyntheticTag(s), 7);
  EXPECT_FALSE(m.detected);
  EXPECT_EQ(m.reason, TagRejection::kNoTag);
  EXPECT_EQ(m.tag_id, -1);
  EXPECT_EQ(m.distance_m, 0.0);
  EXPECT_EQ(m.processed_utime, 7);
  EXPECT_TRUE(allFinite(m));
}

TEST(TagPerception, OnlyAcceptedIdsAreMeasuredAndOnlyTheTargetIsTheFeature) {
  testing::SyntheticTagScene s = sceneAt(Vec3(0.2, 0.1, 3.0), 0.1, 0.1);
  s.tag_id = 5;
  const image_t f = testing::renderSyntheticTag(s);
  TagPerception only0{PerceptionParams()};
  const TagDetection a = process(only0, f, 0);
  EXPECT_FALSE(a.detected);
  EXPECT_EQ(a.reason, TagRejection::kWrongId);
  EXPECT_EQ(a.tag_id, -1);
  EXPECT_TRUE(a.tags.empty());
  EXPECT_EQ(only0.wrongIdTags(), 1);
  // Accepted but not the target (the first accepted id): measured, listed, not the feature.
  PerceptionParams p;
  p.accepted_ids = {0, 5};
  TagPerception both(p);
  const TagDetection b = process(both, f, 0);
  EXPECT_FALSE(b.detected);
  EXPECT_EQ(b.reason, TagRejection::kOtherTag);
  EXPECT_EQ(b.tag_id, -1);
  ASSERT_EQ(b.tags.size(), 1u);
  EXPECT_EQ(b.tags[0].tag_id, 5);
  EXPECT_NEAR(b.tags[0].distance_m, s.p_c.norm(), 0.005 * s.p_c.norm());
  // The target: the feature, and the same measurement in tags[].
  p.target_id = 5;
  TagPerception target5(p);
  const TagDetection c = process(target5, f, 0);
  ASSERT_TRUE(c.detected) << reasonString(c.reason);
  EXPECT_EQ(c.tag_id, 5);
  ASSERT_EQ(c.tags.size(), 1u);
  EXPECT_EQ(c.tags[0].p_lc_c, c.p_lc_c);
  EXPECT_EQ(c.tags[0].distance_m, b.tags[0].distance_m);
  EXPECT_EQ(both.wrongIdTags(), 0);
}

TEST(TagPerception, HalfVisibleTagIsNotDetected) {
  TagPerception tp{PerceptionParams()};
  const model::CameraIntrinsics k;
  // Tag centre exactly on the right image edge.
  const double x = (k.width_px - 0.5 - k.cx_px) / k.fx_px;
  const testing::SyntheticTagScene s = sceneAt(Vec3(3.0 * x, 0.0, 3.0), 0.0, 0.0);
  std::array<Vec2, 4> c;
  ASSERT_TRUE(testing::trueCornersPx(s, &c));
  const model::PinholeCamera cam(k);
  int inside = 0;
  for (const Vec2& p : c) inside += cam.inImage(p) ? 1 : 0;
  ASSERT_EQ(inside, 2);
  const TagDetection m = process(tp, testing::renderSyntheticTag(s), 0);
  EXPECT_FALSE(m.detected);
  EXPECT_NE(m.reason, TagRejection::kNone);
}

TEST(TagPerception, ThresholdsRejectWithTheirReason) {
  const image_t f = testing::renderSyntheticTag(sceneAt(Vec3(0.3, 0.2, 4.0), 0.2, 0.2));
  PerceptionParams p;
  p.max_reprojection_error_px = 1e-3;
  TagPerception strict_reproj(p);
  const TagDetection a = process(strict_reproj, f, 0);
  EXPECT_FALSE(a.detected);
  EXPECT_EQ(a.reason, TagRejection::kReprojection);
  EXPECT_GT(a.reprojection_error_px, 1e-3);  // the rejected candidate is kept for diagnostics
  p = PerceptionParams();
  p.min_decision_margin = 1000.0;
  TagPerception strict_margin(p);
  const TagDetection b = process(strict_margin, f, 0);
  EXPECT_FALSE(b.detected);
  EXPECT_EQ(b.reason, TagRejection::kLowMargin);
  EXPECT_EQ(b.distance_m, 0.0);
}

TEST(TagPerception, AprilTagPoseMethodGivesTheSameFeature) {
  PerceptionParams p;
  p.pose_method = "apriltag";
  TagPerception tp(p);
  const testing::SyntheticTagScene s = sceneAt(Vec3(-0.7, 0.4, 6.0), 0.4, -0.6);
  const TagDetection m = process(tp, testing::renderSyntheticTag(s), 0);
  ASSERT_TRUE(m.detected) << reasonString(m.reason);
  EXPECT_NEAR(m.distance_m, s.p_c.norm(), 0.01 * s.p_c.norm());
  EXPECT_LT(angleDeg(bearingOf(m), s.p_c), 0.05);
  EXPECT_LT(m.q_ct.angularDistance(s.q_ct) * 180.0 / M_PI, 1.5);
}

image_t validFrame() {
  image_t f;
  f.utime = 10;
  f.seq = 3;
  f.width = 64;
  f.height = 48;
  f.stride = 64;
  f.format = "mono8";
  f.fx = f.fy = 50.0;
  f.cx = 32;
  f.cy = 24;
  for (double& d : f.distortion) d = 0.0;
  f.size = 64 * 48;
  f.data.assign(static_cast<std::size_t>(f.size), 128);
  return f;
}

TEST(TagPerception, InvalidFramesAreCountedAndAnswered) {
  TagPerception tp{PerceptionParams()};
  struct Case {
    const char* what;
    void (*mutate)(image_t&);
    TagRejection reason;
  };
  const Case cases[] = {
      {"rgb8", [](image_t& f) { f.format = "rgb8"; }, TagRejection::kBadFormat},
      {"empty format", [](image_t& f) { f.format = ""; }, TagRejection::kBadFormat},
      {"stride < width",
       [](image_t& f) {
         f.stride = 63;
         f.size = 63 * 48;
         f.data.resize(63 * 48);
       },
       TagRejection::kBadSize},
      {"zero width", [](image_t& f) { f.width = 0; }, TagRejection::kBadSize},
      {"negative height", [](image_t& f) { f.height = -48; }, TagRejection::kBadSize},
      {"size > stride*height",
       [](image_t& f) {
         f.size += 5;
         f.data.resize(f.size);
       },
       TagRejection::kBadSize},
      {"truncated",
       [](image_t& f) {
         f.size -= 640;
         f.data.resize(f.size);
       },
       TagRejection::kTruncated},
      {"no data",
       [](image_t& f) {
         f.size = 0;
         f.data.clear();
       },
       TagRejection::kTruncated},
      {"fx = 0", [](image_t& f) { f.fx = 0.0; }, TagRejection::kBadIntrinsics},
      {"fy < 0", [](image_t& f) { f.fy = -3.0; }, TagRejection::kBadIntrinsics},
      {"cx NaN", [](image_t& f) { f.cx = std::nan(""); }, TagRejection::kBadIntrinsics},
      {"k1 inf", [](image_t& f) { f.distortion[0] = INFINITY; }, TagRejection::kBadIntrinsics},
      {"tiny",
       [](image_t& f) {
         f.width = f.stride = 4;
         f.height = 4;
         f.size = 16;
         f.data.resize(16);
       },
       TagRejection::kBadSize},
  };
  std::int64_t n = 0;
  for (const Case& c : cases) {
    image_t f = validFrame();
    c.mutate(f);
    const TagDetection m = process(tp, f, 99);
    ++n;
    EXPECT_FALSE(m.detected) << c.what;
    EXPECT_EQ(m.reason, c.reason) << c.what;
    EXPECT_EQ(m.utime, 10) << c.what;
    EXPECT_EQ(m.image_seq, 3) << c.what;
    EXPECT_EQ(m.tag_id, -1) << c.what;
    EXPECT_TRUE(allFinite(m)) << c.what;
    EXPECT_EQ(tp.counters().dropped_invalid, n) << c.what;
  }
  EXPECT_EQ(tp.counters().received, 0);
  // The valid frame itself passes.
  EXPECT_EQ(process(tp, validFrame(), 0).reason, TagRejection::kNoTag);
  EXPECT_EQ(tp.counters().received, 1);
}

TEST(TagPerception, RandomFramesNeverCrashAndAlwaysAnswerFinitely) {
  TagPerception tp{PerceptionParams()};
  std::mt19937 rng(1234);
  std::uniform_int_distribution<int> dim(1, 200), byte(0, 255);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 150; ++i) {
    image_t f;
    f.utime = i;
    f.seq = i;
    f.width = i % 10 == 0 ? 640 : dim(rng);
    f.height = i % 10 == 0 ? 480 : dim(rng);
    f.stride = f.width + (i % 3 == 0 ? dim(rng) % 7 : 0) - (i % 17 == 0 ? 1 : 0);
    f.format = i % 13 == 0 ? "mono16" : "mono8";
    f.fx = 300.0 * (1.0 + u(rng)) + (i % 11 == 0 ? -400.0 : 0.0);
    f.fy = 300.0 * (1.0 + u(rng));
    f.cx = 1000.0 * u(rng);
    f.cy = 1000.0 * u(rng);
    for (double& d : f.distortion) d = (i % 2 == 0) ? 0.5 * u(rng) : 0.0;
    const int rows = f.height + (i % 7 == 0 ? -1 : 0);
    f.size = std::max(0, f.stride * rows);
    f.data.resize(static_cast<std::size_t>(f.size));
    for (auto& b : f.data) b = static_cast<std::uint8_t>(byte(rng));
    const TagDetection m = process(tp, f, i);
    EXPECT_TRUE(allFinite(m)) << "frame " << i;
    EXPECT_EQ(m.utime, i);
    if (!m.detected) {
      EXPECT_NE(m.reason, TagRejection::kNone);
    }
  }
  EXPECT_EQ(tp.counters().received + tp.counters().dropped_invalid, 150);
}

}  // namespace
}  // namespace pcvpc::perception
