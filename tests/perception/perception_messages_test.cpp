// The perception node's conversions: CAMERA → frame view → CAMERA and TAG → detection → TAG keep
// every field, the reasons map one to one to the TAG contract's strings, and a self-contradicting
// image message is refused rather than viewed.
#include <gtest/gtest.h>

#include "pcvpc/perception/perception_messages.hpp"

namespace pcvpc::perception {
namespace {

template <class Msg>
std::vector<std::uint8_t> encoded(const Msg& m) {
  std::vector<std::uint8_t> e(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(e.data(), 0, static_cast<int>(e.size()));
  return e;
}

image_t fullImage() {
  image_t m{};
  m.utime = 1234567;
  m.seq = 42;
  m.width = 5;
  m.height = 3;
  m.stride = 7;
  m.format = "mono8";
  m.fx = 268.5;
  m.fy = 270.25;
  m.cx = 2.5;
  m.cy = 1.25;
  const double d[5] = {-0.28, 0.07, 1e-3, -2e-3, 0.01};
  for (int i = 0; i < 5; ++i) m.distortion[i] = d[i];
  m.size = m.stride * m.height;
  for (int i = 0; i < m.size; ++i) m.data.push_back(static_cast<std::uint8_t>(17 * i + 3));
  return m;
}

TEST(PerceptionMessages, ImageRoundTripsFieldByFieldThroughAView) {
  const image_t m = fullImage();
  const std::optional<ImageFrame> f = frameOf(m);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->utime, m.utime);
  EXPECT_EQ(f->seq, m.seq);
  EXPECT_EQ(f->width_px, m.width);
  EXPECT_EQ(f->height_px, m.height);
  EXPECT_EQ(f->stride_bytes, m.stride);
  EXPECT_EQ(f->format, PixelFormat::kMono8);
  EXPECT_EQ(f->data, m.data.data());  // a view, not a copy
  EXPECT_EQ(f->size_bytes, m.data.size());
  EXPECT_EQ(f->fx_px, m.fx);
  EXPECT_EQ(f->fy_px, m.fy);
  EXPECT_EQ(f->cx_px, m.cx);
  EXPECT_EQ(f->cy_px, m.cy);
  for (int i = 0; i < 5; ++i)
    EXPECT_EQ(f->distortion[static_cast<std::size_t>(i)], m.distortion[i]);
  const image_t back = toMessage(*f);
  EXPECT_EQ(back.format, m.format);
  EXPECT_EQ(back.size, m.size);
  EXPECT_EQ(back.data, m.data);
  EXPECT_EQ(encoded(back), encoded(m));
}

TEST(PerceptionMessages, OtherFormatsAreUnsupportedAndContradictionsRefused) {
  image_t m = fullImage();
  m.format = "rgb8";
  EXPECT_EQ(frameOf(m)->format, PixelFormat::kUnsupported);
  m = fullImage();
  m.size -= 1;  // the size field no longer counts the bytes
  EXPECT_FALSE(frameOf(m).has_value());
  m.size = -1;
  EXPECT_FALSE(frameOf(m).has_value());
}

TEST(PerceptionMessages, DetectionRoundTripsFieldByField) {
  tag_detection_t m{};
  m.utime = 5000000;
  m.processed_utime = 5012000;
  m.image_seq = 150;
  m.detected = true;
  m.reason = "";
  m.tag_id = 3;
  for (int j = 0; j < 4; ++j) {
    m.corners_px[j][0] = 100.25 + 10 * j;
    m.corners_px[j][1] = 200.5 - 7 * j;
  }
  m.center_px[0] = 115.125;
  m.center_px[1] = 190.75;
  const double q_cl[4] = {0.98, 0.1, -0.17, 0.0}, q_ct[4] = {0.1, 0.2, 0.9, -0.3};
  for (int i = 0; i < 4; ++i) {
    m.q_cl[i] = q_cl[i];
    m.q_ct[i] = q_ct[i];
  }
  m.bearing[0] = 0.2;
  m.bearing[1] = -0.34;
  m.bearing[2] = 0.92;
  m.distance = 6.25;
  m.p_c[0] = 1.25;
  m.p_c[1] = -2.125;
  m.p_c[2] = 5.75;
  m.reprojection_error_px = 0.07;
  m.decision_margin = 143.5;
  m.hamming = 1;
  for (int k = 0; k < 2; ++k) {  // tags[]: two entries, every field distinct
    detected_tag_t t{};
    t.tag_id = 3 + 4 * k;
    for (int j = 0; j < 4; ++j) {
      t.corners_px[j][0] = 10.5 * (j + 1) + k;
      t.corners_px[j][1] = 20.25 * (j + 1) - k;
      t.q_cl[j] = q_cl[(j + k) % 4];
      t.q_ct[j] = q_ct[(j + 2 * k) % 4];
    }
    t.center_px[0] = 33.5 + k;
    t.center_px[1] = 44.75 - k;
    for (int i = 0; i < 3; ++i) {
      t.bearing[i] = 0.125 * (i + 1) + k;
      t.p_c[i] = -1.5 * (i + 1) + k;
    }
    t.distance = 7.5 + k;
    t.reprojection_error_px = 0.0625 * (k + 1);
    t.decision_margin = 90.0 + k;
    t.hamming = k;
    m.tags.push_back(t);
  }
  m.num_tags = 2;
  const TagDetection d = fromMessage(m);
  ASSERT_EQ(d.tags.size(), 2u);
  EXPECT_EQ(d.tags[1].tag_id, 7);
  EXPECT_EQ(d.tags[1].corners_px[3],
            model::Vec2(m.tags[1].corners_px[3][0], m.tags[1].corners_px[3][1]));
  EXPECT_EQ(d.tags[1].q_ct.w(), m.tags[1].q_ct[0]);
  EXPECT_EQ(d.tags[0].p_lc_c, model::Vec3(m.tags[0].p_c[0], m.tags[0].p_c[1], m.tags[0].p_c[2]));
  EXPECT_EQ(d.tags[1].hamming, 1);
  EXPECT_EQ(d.reason, TagRejection::kNone);
  EXPECT_EQ(d.corners_px[2], model::Vec2(m.corners_px[2][0], m.corners_px[2][1]));
  EXPECT_EQ(d.q_ct.w(), m.q_ct[0]);  // (w, x, y, z) in the message
  EXPECT_EQ(d.q_ct.z(), m.q_ct[3]);
  EXPECT_EQ(d.p_lc_c, model::Vec3(m.p_c[0], m.p_c[1], m.p_c[2]));
  EXPECT_EQ(d.bearing_c, model::Vec3(m.bearing[0], m.bearing[1], m.bearing[2]));
  const tag_detection_t back = toMessage(d);
  EXPECT_EQ(back.utime, m.utime);
  EXPECT_EQ(back.processed_utime, m.processed_utime);
  EXPECT_EQ(back.image_seq, m.image_seq);
  EXPECT_EQ(back.detected, m.detected);
  EXPECT_EQ(back.reason, m.reason);
  EXPECT_EQ(back.tag_id, m.tag_id);
  for (int j = 0; j < 4; ++j) {
    EXPECT_EQ(back.corners_px[j][0], m.corners_px[j][0]);
    EXPECT_EQ(back.corners_px[j][1], m.corners_px[j][1]);
    EXPECT_EQ(back.q_cl[j], m.q_cl[j]);
    EXPECT_EQ(back.q_ct[j], m.q_ct[j]);
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(back.bearing[i], m.bearing[i]);
    EXPECT_EQ(back.p_c[i], m.p_c[i]);
  }
  EXPECT_EQ(back.distance, m.distance);
  EXPECT_EQ(back.reprojection_error_px, m.reprojection_error_px);
  EXPECT_EQ(back.decision_margin, m.decision_margin);
  EXPECT_EQ(back.hamming, m.hamming);
  EXPECT_EQ(back.num_tags, 2);
  EXPECT_EQ(encoded(back), encoded(m));  // every byte, tags[] included
}

TEST(PerceptionMessages, EveryRejectionHasItsContractString) {
  const std::pair<TagRejection, const char*> pairs[] = {
      {TagRejection::kNone, ""},
      {TagRejection::kNoTag, "no_tag"},
      {TagRejection::kWrongId, "wrong_id"},
      {TagRejection::kOtherTag, "other_tag"},
      {TagRejection::kHamming, "hamming"},
      {TagRejection::kLowMargin, "low_margin"},
      {TagRejection::kPnpFailed, "pnp_failed"},
      {TagRejection::kReprojection, "reprojection"},
      {TagRejection::kBadFormat, "bad_format"},
      {TagRejection::kBadSize, "bad_size"},
      {TagRejection::kTruncated, "truncated"},
      {TagRejection::kBadIntrinsics, "bad_intrinsics"},
      {TagRejection::kOutOfOrder, "out_of_order"},
  };
  for (const auto& p : pairs) {
    EXPECT_EQ(reasonString(p.first), p.second);
    EXPECT_EQ(rejectionOf(p.second), p.first) << p.second;
    tag_detection_t m{};
    m.reason = p.second;
    m.detected = p.first == TagRejection::kNone;
    m.tag_id = m.detected ? 0 : -1;
    m.q_cl[0] = m.q_ct[0] = 1.0;
    EXPECT_EQ(encoded(toMessage(fromMessage(m))), encoded(m)) << p.second;
  }
  EXPECT_EQ(rejectionOf("decode_failed"), TagRejection::kUnknown);  // not this library's
}

}  // namespace
}  // namespace pcvpc::perception
