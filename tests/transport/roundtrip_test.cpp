// Every LCM type survives encode -> memq:// -> decodeChecked -> re-encode byte for byte.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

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
