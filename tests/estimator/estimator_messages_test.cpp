// The estimator node's conversions: every message field survives message → value → message, the
// value's units and frames are the message's, and the flag bits map one to one.
#include <gtest/gtest.h>

#include <cstring>

#include "pcvpc/estimator/estimator_messages.hpp"

namespace pcvpc::estimator {
namespace {

using model::Vec3;

/// Distinct, non-trivial values (never 0 or 1, which a missed copy could leave by accident).
double val(int i) { return 0.1 + 0.37 * i; }

template <class Msg>
void expectSameBytes(const Msg& a, const Msg& b) {
  // Field by field through the generated encoder: equal encodings ⇔ equal fields.
  std::vector<std::uint8_t> ea(static_cast<std::size_t>(a.getEncodedSize()));
  std::vector<std::uint8_t> eb(static_cast<std::size_t>(b.getEncodedSize()));
  a.encode(ea.data(), 0, static_cast<int>(ea.size()));
  b.encode(eb.data(), 0, static_cast<int>(eb.size()));
  EXPECT_EQ(ea, eb);
}

TEST(EstimatorMessages, ImuRoundTripsFieldByField) {
  imu_t m{};
  m.utime = 1234567;
  for (int i = 0; i < 3; ++i) {
    m.gyro[i] = val(i);
    m.accel[i] = val(i + 3);
  }
  const ImuSample v = fromMessage(m);
  EXPECT_EQ(v.utime, m.utime);
  EXPECT_EQ(v.gyro_b, Vec3(m.gyro[0], m.gyro[1], m.gyro[2]));
  EXPECT_EQ(v.accel_b, Vec3(m.accel[0], m.accel[1], m.accel[2]));
  const imu_t back = toMessage(v);
  EXPECT_EQ(back.utime, m.utime);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(back.gyro[i], m.gyro[i]);
    EXPECT_EQ(back.accel[i], m.accel[i]);
  }
  expectSameBytes(m, back);
}

TEST(EstimatorMessages, VelocityAndHeadingRoundTripFieldByField) {
  velocity_t vm{};
  vm.utime = 2000001;
  for (int i = 0; i < 3; ++i) vm.v_body[i] = -val(i);
  vm.sigma = 0.05;
  const VelocityMeasurement v = fromMessage(vm);
  EXPECT_EQ(v.v_b, Vec3(vm.v_body[0], vm.v_body[1], vm.v_body[2]));
  EXPECT_EQ(v.sigma_m_s, vm.sigma);
  const velocity_t vback = toMessage(v);
  EXPECT_EQ(vback.utime, vm.utime);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(vback.v_body[i], vm.v_body[i]);
  EXPECT_EQ(vback.sigma, vm.sigma);
  expectSameBytes(vm, vback);

  heading_t hm{};
  hm.utime = 2000002;
  hm.yaw = -2.5;
  hm.sigma = 0.0175;
  const HeadingMeasurement h = fromMessage(hm);
  EXPECT_EQ(h.yaw_rad, hm.yaw);
  EXPECT_EQ(h.sigma_rad, hm.sigma);
  const heading_t hback = toMessage(h);
  EXPECT_EQ(hback.utime, hm.utime);
  EXPECT_EQ(hback.yaw, hm.yaw);
  EXPECT_EQ(hback.sigma, hm.sigma);
  expectSameBytes(hm, hback);
}

TEST(EstimatorMessages, TagObservationKeepsTheFeatureFieldsUnnormalised) {
  tag_detection_t m{};
  m.utime = 3000000;
  m.detected = true;
  m.tag_id = 0;
  // Not unit length: the estimator, not the conversion, judges and normalises it.
  m.q_cl[0] = 0.9;
  m.q_cl[1] = 0.2;
  m.q_cl[2] = -0.3;
  m.q_cl[3] = 0.05;
  m.distance = 7.25;
  m.q_ct[0] = 1.0;
  const TagObservation v = fromMessage(m);
  EXPECT_EQ(v.utime, m.utime);
  EXPECT_TRUE(v.detected);
  EXPECT_EQ(v.q_cl.w(), m.q_cl[0]);  // (w, x, y, z) in the message, Eigen's accessors here
  EXPECT_EQ(v.q_cl.x(), m.q_cl[1]);
  EXPECT_EQ(v.q_cl.y(), m.q_cl[2]);
  EXPECT_EQ(v.q_cl.z(), m.q_cl[3]);
  EXPECT_EQ(v.distance_m, m.distance);
  // The observation carries the feature only; with the diagnostics zero the message is exact.
  expectSameBytes(m, toMessage(v));
  tag_detection_t none{};
  none.utime = 3000001;
  none.tag_id = -1;
  none.q_cl[0] = none.q_ct[0] = 1.0;
  expectSameBytes(none, toMessage(fromMessage(none)));
}

TEST(EstimatorMessages, EstimateRoundTripsFieldByField) {
  state_estimate_t m{};
  m.utime = 4000000;
  m.image_utime = 3960000;
  for (int i = 0; i < 3; ++i) {
    m.v_w[i] = val(i);
    m.omega_b[i] = val(i + 3);
    m.gyro_bias[i] = 1e-3 * val(i + 6);
    m.accel_bias[i] = 1e-2 * val(i + 9);
    m.sigma_v_w[i] = 0.01 * val(i + 12);
    m.sigma_att[i] = 0.001 * val(i + 15);
  }
  const double q_wb[4] = {0.5, 0.5, -0.5, 0.5}, q_cl[4] = {0.8, 0.6, 0.0, 0.0};
  std::memcpy(m.q_wb, q_wb, sizeof(q_wb));
  std::memcpy(m.q_cl, q_cl, sizeof(q_cl));
  m.distance = 6.5;
  m.feature_valid = true;
  m.feature_age_s = 0.04;
  m.sigma_bearing = 0.003;
  m.sigma_distance = 0.07;
  m.flags = state_estimate_t::FLAG_VELOCITY_STALE | state_estimate_t::FLAG_TAG_STALE;
  const double q_ct[4] = {0.6, 0.0, 0.8, 0.0};
  std::memcpy(m.q_ct, q_ct, sizeof(q_ct));
  m.orientation_valid = true;
  m.sigma_q_ct = 0.012;
  const Estimate v = fromMessage(m);
  EXPECT_EQ(v.q_ct.w(), 0.6);
  EXPECT_EQ(v.q_ct.y(), 0.8);
  EXPECT_EQ(v.q_wb.w(), 0.5);
  EXPECT_EQ(v.q_wb.y(), -0.5);
  EXPECT_EQ(v.flags, EstimateFlag::kVelocityStale | EstimateFlag::kTagStale);
  const state_estimate_t back = toMessage(v);
  EXPECT_EQ(back.utime, m.utime);
  EXPECT_EQ(back.image_utime, m.image_utime);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(back.v_w[i], m.v_w[i]);
    EXPECT_EQ(back.omega_b[i], m.omega_b[i]);
    EXPECT_EQ(back.gyro_bias[i], m.gyro_bias[i]);
    EXPECT_EQ(back.accel_bias[i], m.accel_bias[i]);
    EXPECT_EQ(back.sigma_v_w[i], m.sigma_v_w[i]);
    EXPECT_EQ(back.sigma_att[i], m.sigma_att[i]);
  }
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(back.q_wb[i], m.q_wb[i]);
    EXPECT_EQ(back.q_cl[i], m.q_cl[i]);
    EXPECT_EQ(back.q_ct[i], m.q_ct[i]);
  }
  EXPECT_EQ(back.orientation_valid, m.orientation_valid);
  EXPECT_EQ(back.sigma_q_ct, m.sigma_q_ct);
  EXPECT_EQ(back.distance, m.distance);
  EXPECT_EQ(back.feature_valid, m.feature_valid);
  EXPECT_EQ(back.feature_age_s, m.feature_age_s);
  EXPECT_EQ(back.sigma_bearing, m.sigma_bearing);
  EXPECT_EQ(back.sigma_distance, m.sigma_distance);
  EXPECT_EQ(back.flags, m.flags);
  expectSameBytes(m, back);
}

TEST(EstimatorMessages, EachFlagMapsToItsOwnMessageBit) {
  const std::pair<EstimateFlag, std::int32_t> pairs[] = {
      {EstimateFlag::kImuStale, state_estimate_t::FLAG_IMU_STALE},
      {EstimateFlag::kVelocityStale, state_estimate_t::FLAG_VELOCITY_STALE},
      {EstimateFlag::kHeadingStale, state_estimate_t::FLAG_HEADING_STALE},
      {EstimateFlag::kTagStale, state_estimate_t::FLAG_TAG_STALE},
      {EstimateFlag::kNotInitialised, state_estimate_t::FLAG_NOT_INITIALISED},
  };
  EXPECT_EQ(toMessageFlags(EstimateFlags()), 0);
  std::int32_t all = 0;
  EstimateFlags every;
  for (const auto& p : pairs) {
    EXPECT_EQ(toMessageFlags(p.first), p.second);
    EXPECT_EQ(fromMessageFlags(p.second), EstimateFlags(p.first));
    all |= p.second;
    every.set(p.first);
  }
  EXPECT_EQ(toMessageFlags(every), all);
  EXPECT_EQ(fromMessageFlags(all), every);
  EXPECT_TRUE(fromMessageFlags(1 << 20).none());  // a bit the library does not know
}

}  // namespace
}  // namespace pcvpc::estimator
