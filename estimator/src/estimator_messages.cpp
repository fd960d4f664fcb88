#include "pcvpc/estimator/estimator_messages.hpp"

#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::estimator {
namespace {

using model::Vec3;

Vec3 vec3Of(const double* a) { return Vec3(a[0], a[1], a[2]); }
void copyVec3(const Vec3& v, double* a) {
  for (int i = 0; i < 3; ++i) a[i] = v[i];
}

/// The library's flags and the message's bits, side by side.
struct FlagBit {
  EstimateFlag flag;
  std::int32_t bit;
};
constexpr FlagBit kFlagBits[] = {
    {EstimateFlag::kImuStale, state_estimate_t::FLAG_IMU_STALE},
    {EstimateFlag::kVelocityStale, state_estimate_t::FLAG_VELOCITY_STALE},
    {EstimateFlag::kHeadingStale, state_estimate_t::FLAG_HEADING_STALE},
    {EstimateFlag::kTagStale, state_estimate_t::FLAG_TAG_STALE},
    {EstimateFlag::kNotInitialised, state_estimate_t::FLAG_NOT_INITIALISED},
};

}  // namespace

std::int32_t toMessageFlags(EstimateFlags f) {
  std::int32_t bits = 0;
  for (const FlagBit& fb : kFlagBits) {
    if (f.has(fb.flag)) bits |= fb.bit;
  }
  return bits;
}

EstimateFlags fromMessageFlags(std::int32_t bits) {
  EstimateFlags f;
  for (const FlagBit& fb : kFlagBits) {
    if ((bits & fb.bit) != 0) f.set(fb.flag);
  }
  return f;
}

ImuSample fromMessage(const imu_t& m) {
  ImuSample v;
  v.utime = m.utime;
  v.gyro_b = vec3Of(m.gyro);
  v.accel_b = vec3Of(m.accel);
  return v;
}

VelocityMeasurement fromMessage(const velocity_t& m) {
  VelocityMeasurement v;
  v.utime = m.utime;
  v.v_b = vec3Of(m.v_body);
  v.sigma_m_s = m.sigma;
  return v;
}

HeadingMeasurement fromMessage(const heading_t& m) {
  HeadingMeasurement v;
  v.utime = m.utime;
  v.yaw_rad = m.yaw;
  v.sigma_rad = m.sigma;
  return v;
}

TagObservation fromMessage(const tag_detection_t& m) {
  TagObservation v;
  v.utime = m.utime;
  v.detected = m.detected;
  v.q_cl = model::fromWxyz(m.q_cl);
  v.distance_m = m.distance;
  v.q_ct = model::fromWxyz(m.q_ct);
  for (const detected_tag_t& t : m.tags) {
    TagObservation::Fix f;
    f.tag_id = t.tag_id;
    f.q_cl = model::fromWxyz(t.q_cl);
    f.distance_m = t.distance;
    f.q_ct = model::fromWxyz(t.q_ct);
    v.tags.push_back(f);
  }
  return v;
}

Estimate fromMessage(const state_estimate_t& m) {
  Estimate v;
  v.utime = m.utime;
  v.image_utime = m.image_utime;
  v.v_w = vec3Of(m.v_w);
  v.q_wb = model::fromWxyz(m.q_wb);
  v.omega_b = vec3Of(m.omega_b);
  v.q_cl = model::fromWxyz(m.q_cl);
  v.distance_m = m.distance;
  v.feature_valid = m.feature_valid;
  v.feature_age_s = m.feature_age_s;
  v.gyro_bias_b = vec3Of(m.gyro_bias);
  v.accel_bias_b = vec3Of(m.accel_bias);
  v.sigma_v_w = vec3Of(m.sigma_v_w);
  v.sigma_att_w = vec3Of(m.sigma_att);
  v.sigma_bearing_rad = m.sigma_bearing;
  v.sigma_distance_m = m.sigma_distance;
  v.orientation_valid = m.orientation_valid;
  v.q_ct = model::fromWxyz(m.q_ct);
  v.sigma_q_ct_rad = m.sigma_q_ct;
  v.target_id = m.target_id;
  v.flags = fromMessageFlags(m.flags);
  return v;
}

imu_t toMessage(const ImuSample& v) {
  imu_t m{};
  m.utime = v.utime;
  copyVec3(v.gyro_b, m.gyro);
  copyVec3(v.accel_b, m.accel);
  return m;
}

velocity_t toMessage(const VelocityMeasurement& v) {
  velocity_t m{};
  m.utime = v.utime;
  copyVec3(v.v_b, m.v_body);
  m.sigma = v.sigma_m_s;
  return m;
}

heading_t toMessage(const HeadingMeasurement& v) {
  heading_t m{};
  m.utime = v.utime;
  m.yaw = v.yaw_rad;
  m.sigma = v.sigma_rad;
  return m;
}

tag_detection_t toMessage(const TagObservation& v) {
  tag_detection_t m{};
  m.utime = v.utime;
  m.detected = v.detected;
  m.tag_id = v.detected ? 0 : -1;
  model::toWxyz(v.q_cl, m.q_cl);
  m.distance = v.distance_m;
  if (v.q_ct.coeffs().allFinite()) {
    model::toWxyz(v.q_ct, m.q_ct);
  } else {
    m.q_ct[0] = 1.0;  // a message carries no NaN: an unset orientation goes out as identity
  }
  for (const TagObservation::Fix& f : v.tags) {
    detected_tag_t t{};
    t.tag_id = f.tag_id;
    model::toWxyz(f.q_cl, t.q_cl);
    t.distance = f.distance_m;
    if (f.q_ct.coeffs().allFinite()) {
      model::toWxyz(f.q_ct, t.q_ct);
    } else {
      t.q_ct[0] = 1.0;
    }
    m.tags.push_back(t);
  }
  m.num_tags = static_cast<std::int32_t>(m.tags.size());
  return m;
}

state_estimate_t toMessage(const Estimate& v) {
  state_estimate_t m{};
  m.utime = v.utime;
  m.image_utime = v.image_utime;
  copyVec3(v.v_w, m.v_w);
  model::toWxyz(v.q_wb, m.q_wb);
  copyVec3(v.omega_b, m.omega_b);
  model::toWxyz(v.q_cl, m.q_cl);
  m.distance = v.distance_m;
  m.feature_valid = v.feature_valid;
  m.feature_age_s = v.feature_age_s;
  copyVec3(v.gyro_bias_b, m.gyro_bias);
  copyVec3(v.accel_bias_b, m.accel_bias);
  copyVec3(v.sigma_v_w, m.sigma_v_w);
  copyVec3(v.sigma_att_w, m.sigma_att);
  m.sigma_bearing = v.sigma_bearing_rad;
  m.sigma_distance = v.sigma_distance_m;
  m.orientation_valid = v.orientation_valid;
  model::toWxyz(v.q_ct, m.q_ct);
  m.sigma_q_ct = v.sigma_q_ct_rad;
  m.target_id = v.target_id;
  m.flags = toMessageFlags(v.flags);
  return m;
}

}  // namespace pcvpc::estimator
