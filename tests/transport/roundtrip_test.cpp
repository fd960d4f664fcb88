// Every LCM type survives encode -> memq:// -> decodeChecked -> re-encode byte for byte.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <array>
#include <map>

#include "sample_messages.hpp"

namespace pcvpc {
namespace {

struct Inbox {
  std::map<std::string, std::vector<std::uint8_t>> got;
  void onMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    const auto* p = static_cast<const std::uint8_t*>(rbuf->data);
    got[channel] = std::vector<std::uint8_t>(p, p + rbuf->data_size);
  }
};

template <class Msg>
void expectRoundTrip(lcm::LCM& lcm, Inbox& inbox, const std::string& channel, const Msg& msg) {
  const std::vector<std::uint8_t> sent = test::encode(msg);
  ASSERT_EQ(lcm.publish(channel, sent.data(), static_cast<unsigned>(sent.size())), 0);
  while (lcm.handleTimeout(0) > 0) {
  }
  ASSERT_EQ(inbox.got.count(channel), 1u) << channel;
  const auto& bytes = inbox.got[channel];
  transport::InputCounters c;
  const auto decoded =
      transport::decodeChecked<Msg>(bytes.data(), static_cast<int>(bytes.size()), transport::kNoReceiverClock, &c);
  ASSERT_TRUE(decoded.has_value()) << channel;
  EXPECT_EQ(c.received, 1);
  EXPECT_EQ(test::encode(*decoded), sent) << channel;
  EXPECT_EQ(decoded->utime, msg.utime);
}

// The decode as every lcm-gen user writes it: a local, decoded, its fields read. lcm-gen writes
// the doubles through an int64_t pointer, so under the compiler's default strict aliasing at -O2
// or -O3 the optimiser may take the local's fields as never written after the zero
// initialisation (they came back all zero); pcvpc_lcmtypes builds its users with
// -fno-strict-aliasing.
std::array<double, 6> decodedImu(const std::vector<std::uint8_t>& bytes) {
  imu_t m{};
  m.decode(bytes.data(), 0, static_cast<int>(bytes.size()));
  return {m.accel[0], m.accel[1], m.accel[2], m.gyro[0], m.gyro[1], m.gyro[2]};
}

TEST(LcmTypes, LcmGenDecodesDoubleArrays) {
  imu_t sent{};
  sent.utime = 5;
  for (int i = 0; i < 3; ++i) {
    sent.accel[i] = 1.5 + i;
    sent.gyro[i] = -0.25 * (i + 1);
  }
  const std::array<double, 6> got = decodedImu(test::encode(sent));
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(got[i], 1.5 + i) << i;
    EXPECT_EQ(got[3 + i], -0.25 * (i + 1)) << i;
  }
}

TEST(LcmTypes, EveryTypeRoundTripsOverMemq) {
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());
  Inbox inbox;
  lcm.subscribe("RT_.*", &Inbox::onMessage, &inbox);
  expectRoundTrip(lcm, inbox, "RT_IMU", test::sampleImu(1));
  expectRoundTrip(lcm, inbox, "RT_VELOCITY", test::sampleVelocity(1));
  expectRoundTrip(lcm, inbox, "RT_HEADING", test::sampleHeading(1));
  expectRoundTrip(lcm, inbox, "RT_CAMERA", test::sampleImage(1));
  expectRoundTrip(lcm, inbox, "RT_TAG", test::sampleTag(1));
  expectRoundTrip(lcm, inbox, "RT_STATE_ESTIMATE", test::sampleEstimate(1));
  expectRoundTrip(lcm, inbox, "RT_CONTROL", test::sampleControl(1));
  expectRoundTrip(lcm, inbox, "RT_MPC_PLAN", test::samplePlan(1));
  expectRoundTrip(lcm, inbox, "RT_REFERENCE", test::sampleReference(1));
  expectRoundTrip(lcm, inbox, "RT_SIM_TRUTH", test::sampleTruth(1));
  expectRoundTrip(lcm, inbox, "RT_SIM_STATUS", test::sampleStatus(1));
  expectRoundTrip(lcm, inbox, "RT_NODE_HEALTH", test::sampleHealth(1));
}

TEST(LcmTypes, DecodedFieldsMatchWhatWasSent) {
  const auto plan = test::samplePlan(3);
  const auto bytes = test::encode(plan);
  transport::InputCounters c;
  const auto d =
      transport::decodeChecked<mpc_plan_t>(bytes.data(), static_cast<int>(bytes.size()), transport::kNoReceiverClock, &c);
  ASSERT_TRUE(d);
  ASSERT_EQ(d->x.size(), 21u);
  ASSERT_EQ(d->x[20].size(), 12u);
  EXPECT_DOUBLE_EQ(d->x[20][11], plan.x[20][11]);
  EXPECT_DOUBLE_EQ(d->u[19][3], plan.u[19][3]);
  EXPECT_EQ(d->status, mpc_plan_t::STATUS_OK);
}

}  // namespace
}  // namespace pcvpc
