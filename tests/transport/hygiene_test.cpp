// Bad payloads are counted and dropped, never crash: truncated, random bytes, wrong type,
// trailing garbage, non-finite values, out-of-order timestamps.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "sample_messages.hpp"

namespace pcvpc {
namespace {

using transport::decodeChecked;
using transport::InputCounters;
constexpr transport::ReceiverClock kNoClock = transport::kNoReceiverClock;

TEST(Hygiene, TruncatedMessageIsCountedAndDropped) {
  const auto bytes = test::encode(test::samplePlan(1));
  InputCounters c;
  for (std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{7}, std::size_t{8},
                        bytes.size() / 2, bytes.size() - 1}) {
    EXPECT_FALSE(decodeChecked<mpc_plan_t>(bytes.data(), static_cast<int>(n), kNoClock, &c)) << n;
  }
  // Cut inside a fixed-size field: truncated; cut inside x[num_nodes][12]: the count lies.
  EXPECT_EQ(c.dropped_decode, 5);
  EXPECT_EQ(c.dropped_length, 1);
  EXPECT_EQ(c.dropped(), 6);
  EXPECT_EQ(c.received, 0);
}

TEST(Hygiene, RandomBytesNeverDecodeAndNeverCrash) {
  std::mt19937 rng(42);
  InputCounters c;
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<std::uint8_t> junk(static_cast<std::size_t>(1 + rng() % 600));
    for (auto& b : junk) b = static_cast<std::uint8_t>(rng());
    EXPECT_FALSE(decodeChecked<image_t>(junk.data(), static_cast<int>(junk.size()), kNoClock, &c));
    EXPECT_FALSE(decodeChecked<imu_t>(junk.data(), static_cast<int>(junk.size()), kNoClock, &c));
  }
  EXPECT_EQ(c.dropped(), 4000);
}

TEST(Hygiene, WrongTypeFailsOnFingerprint) {
  const auto bytes = test::encode(test::sampleImu(1));
  InputCounters c;
  EXPECT_FALSE(
      decodeChecked<heading_t>(bytes.data(), static_cast<int>(bytes.size()), kNoClock, &c));
  EXPECT_EQ(c.dropped_decode, 1);
}

TEST(Hygiene, TrailingBytesAreRejected) {
  auto bytes = test::encode(test::sampleImu(1));
  bytes.push_back(0);
  InputCounters c;
  EXPECT_FALSE(decodeChecked<imu_t>(bytes.data(), static_cast<int>(bytes.size()), kNoClock, &c));
  EXPECT_EQ(c.dropped_decode, 1);
}

TEST(Hygiene, NonFiniteFieldsAreCountedSeparately) {
  InputCounters c;
  auto imu = test::sampleImu(1);
  imu.gyro[2] = std::nan("");
  auto b1 = test::encode(imu);
  EXPECT_FALSE(decodeChecked<imu_t>(b1.data(), static_cast<int>(b1.size()), kNoClock, &c));
  auto est = test::sampleEstimate(1);
  est.distance = INFINITY;
  auto b2 = test::encode(est);
  EXPECT_FALSE(
      decodeChecked<state_estimate_t>(b2.data(), static_cast<int>(b2.size()), kNoClock, &c));
  auto plan = test::samplePlan(1);
  plan.x[7][4] = -INFINITY;
  auto b3 = test::encode(plan);
  EXPECT_FALSE(decodeChecked<mpc_plan_t>(b3.data(), static_cast<int>(b3.size()), kNoClock, &c));
  auto cmd = test::sampleControl(1);
  cmd.thrust = std::nan("");
  auto b4 = test::encode(cmd);
  EXPECT_FALSE(decodeChecked<control_cmd_t>(b4.data(), static_cast<int>(b4.size()), kNoClock, &c));
  // A non-finite number in any entry of TAG's tags[] (here the second tag's q_ct).
  auto tag = test::sampleTag(1);
  tag.tags.at(1).q_ct[2] = std::nan("");
  auto b5 = test::encode(tag);
  EXPECT_FALSE(
      decodeChecked<tag_detection_t>(b5.data(), static_cast<int>(b5.size()), kNoClock, &c));
  EXPECT_EQ(c.dropped_nonfinite, 5);
  EXPECT_EQ(c.dropped_decode, 0);
  // A clean message still passes afterwards.
  auto ok = test::encode(test::sampleControl(2));
  EXPECT_TRUE(decodeChecked<control_cmd_t>(ok.data(), static_cast<int>(ok.size()), kNoClock, &c));
  EXPECT_EQ(c.received, 1);
}

TEST(Hygiene, TagCountThatContradictsTheEntriesIsNotFinite) {
  // A message built in code whose num_tags disagrees with tags[] (lcm-gen would encode a lie).
  tag_detection_t m = test::sampleTag(1);
  EXPECT_TRUE(transport::allFinite(m));
  m.num_tags = 1;
  EXPECT_FALSE(transport::allFinite(m));
  m.num_tags = -1;
  EXPECT_FALSE(transport::allFinite(m));
}

TEST(Hygiene, MonotonicGateRejectsRepeatsAndReordering) {
  transport::MonotonicGate g;
  EXPECT_TRUE(g.accept(10));
  EXPECT_FALSE(g.accept(10));
  EXPECT_FALSE(g.accept(5));
  EXPECT_TRUE(g.accept(11));
}

TEST(Hygiene, HealthMessageCarriesCounters) {
  InputCounters c;
  c.received = 5;
  c.dropped_decode = 1;
  c.dropped_order = 2;
  const node_health_t h = transport::makeHealth(99, "controller", c);
  EXPECT_EQ(h.node, "controller");
  EXPECT_EQ(h.received, 5);
  EXPECT_EQ(h.dropped_decode, 1);
  EXPECT_EQ(h.dropped_order, 2);
  EXPECT_EQ(c.dropped(), 3);
  // Nodes without a failsafe report none (the controller and the sim fill these themselves).
  EXPECT_EQ(h.failsafe_entries, 0);
  EXPECT_EQ(h.failsafe_exits, 0);
  EXPECT_EQ(h.failsafe_cause, +node_health_t::FAILSAFE_NONE);
}

}  // namespace
}  // namespace pcvpc
