#include "pcvpc/perception/perception_messages.hpp"

#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::perception {
namespace {

constexpr const char* kMono8 = "mono8";

struct ReasonName {
  TagRejection reason;
  const char* name;
};
constexpr ReasonName kReasonNames[] = {
    {TagRejection::kNone, ""},
    {TagRejection::kNoTag, reason::kNoTag},
    {TagRejection::kWrongId, reason::kWrongId},
    {TagRejection::kOtherTag, reason::kOtherTag},
    {TagRejection::kHamming, reason::kHamming},
    {TagRejection::kLowMargin, reason::kLowMargin},
    {TagRejection::kPnpFailed, reason::kPnpFailed},
    {TagRejection::kReprojection, reason::kReprojection},
    {TagRejection::kBadFormat, reason::kBadFormat},
    {TagRejection::kBadSize, reason::kBadSize},
    {TagRejection::kTruncated, reason::kTruncated},
    {TagRejection::kBadIntrinsics, reason::kBadIntrinsics},
    {TagRejection::kOutOfOrder, reason::kOutOfOrder},
    {TagRejection::kUnknown, reason::kUnknown},
};

}  // namespace

std::string reasonString(TagRejection r) {
  for (const ReasonName& rn : kReasonNames) {
    if (rn.reason == r) return rn.name;
  }
  return reason::kUnknown;
}

TagRejection rejectionOf(const std::string& s) {
  for (const ReasonName& rn : kReasonNames) {
    if (s == rn.name) return rn.reason;
  }
  return TagRejection::kUnknown;
}

std::optional<ImageFrame> frameOf(const image_t& m) {
  if (m.size < 0 || static_cast<std::size_t>(m.size) != m.data.size()) return std::nullopt;
  ImageFrame f;
  f.utime = m.utime;
  f.seq = m.seq;
  f.width_px = m.width;
  f.height_px = m.height;
  f.stride_bytes = m.stride;
  f.format = m.format == kMono8 ? PixelFormat::kMono8 : PixelFormat::kUnsupported;
  f.data = m.data.data();
  f.size_bytes = m.data.size();
  f.fx_px = m.fx;
  f.fy_px = m.fy;
  f.cx_px = m.cx;
  f.cy_px = m.cy;
  for (int i = 0; i < 5; ++i) f.distortion[static_cast<std::size_t>(i)] = m.distortion[i];
  f.distortion_model = m.distortion_model;
  for (int i = 0; i < 8; ++i) f.distortion_ext[static_cast<std::size_t>(i)] = m.distortion_ext[i];
  return f;
}

image_t toMessage(const ImageFrame& f) {
  image_t m{};
  m.utime = f.utime;
  m.seq = f.seq;
  m.width = f.width_px;
  m.height = f.height_px;
  m.stride = f.stride_bytes;
  m.format = f.format == PixelFormat::kMono8 ? kMono8 : "";
  m.fx = f.fx_px;
  m.fy = f.fy_px;
  m.cx = f.cx_px;
  m.cy = f.cy_px;
  for (int i = 0; i < 5; ++i) m.distortion[i] = f.distortion[static_cast<std::size_t>(i)];
  m.distortion_model = static_cast<std::int8_t>(f.distortion_model);
  for (int i = 0; i < 8; ++i) m.distortion_ext[i] = f.distortion_ext[static_cast<std::size_t>(i)];
  if (f.data != nullptr) m.data.assign(f.data, f.data + f.size_bytes);
  m.size = static_cast<std::int32_t>(m.data.size());
  return m;
}

namespace {

// A tag's measurement fields have the same names in the target's top level (TagDetection,
// tag_detection_t) and in each listed tag (TagMeasurement, detected_tag_t): one copy each way.
template <class Msg, class Meas>
void readMeasurement(const Msg& m, Meas* t) {
  t->tag_id = m.tag_id;
  for (std::size_t j = 0; j < 4; ++j)
    t->corners_px[j] = model::Vec2(m.corners_px[j][0], m.corners_px[j][1]);
  t->center_px = model::Vec2(m.center_px[0], m.center_px[1]);
  t->q_cl = model::fromWxyz(m.q_cl);
  t->bearing_c = model::Vec3(m.bearing[0], m.bearing[1], m.bearing[2]);
  t->distance_m = m.distance;
  t->p_lc_c = model::Vec3(m.p_c[0], m.p_c[1], m.p_c[2]);
  t->q_ct = model::fromWxyz(m.q_ct);
  t->reprojection_error_px = m.reprojection_error_px;
  t->decision_margin = m.decision_margin;
  t->hamming = m.hamming;
}

template <class Meas, class Msg>
void writeMeasurement(const Meas& t, Msg* m) {
  m->tag_id = t.tag_id;
  for (std::size_t j = 0; j < 4; ++j) {
    m->corners_px[j][0] = t.corners_px[j].x();
    m->corners_px[j][1] = t.corners_px[j].y();
  }
  m->center_px[0] = t.center_px.x();
  m->center_px[1] = t.center_px.y();
  model::toWxyz(t.q_cl, m->q_cl);
  for (int i = 0; i < 3; ++i) {
    m->bearing[i] = t.bearing_c[i];
    m->p_c[i] = t.p_lc_c[i];
  }
  m->distance = t.distance_m;
  model::toWxyz(t.q_ct, m->q_ct);
  m->reprojection_error_px = t.reprojection_error_px;
  m->decision_margin = t.decision_margin;
  m->hamming = t.hamming;
}

}  // namespace

TagDetection fromMessage(const tag_detection_t& m) {
  TagDetection d;
  d.utime = m.utime;
  d.processed_utime = m.processed_utime;
  d.image_seq = m.image_seq;
  d.detected = m.detected;
  d.reason = rejectionOf(m.reason);
  readMeasurement(m, &d);
  d.landmark_tags = m.landmark_tags;
  d.tags.reserve(m.tags.size());
  for (const detected_tag_t& t : m.tags) {
    TagMeasurement& v = d.tags.emplace_back();
    readMeasurement(t, &v);
    v.in_landmark = t.in_landmark;
  }
  return d;
}

tag_detection_t toMessage(const TagDetection& d) {
  tag_detection_t m{};
  m.utime = d.utime;
  m.processed_utime = d.processed_utime;
  m.image_seq = d.image_seq;
  m.detected = d.detected;
  m.reason = reasonString(d.reason);
  writeMeasurement(d, &m);
  m.landmark_tags = d.landmark_tags;
  m.tags.reserve(d.tags.size());
  for (const TagMeasurement& t : d.tags) {
    detected_tag_t& w = m.tags.emplace_back();
    writeMeasurement(t, &w);
    w.in_landmark = t.in_landmark;
  }
  m.num_tags = static_cast<std::int32_t>(m.tags.size());
  return m;
}

}  // namespace pcvpc::perception
