// TIMESYNC: the offset of a simulated autopilot clock found from round trips with known delays;
// the shortest round trip wins, its half is the uncertainty and bounds the true error; a reboot
// restarts the estimate; replies that cannot be ours are not used.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <random>

#include "pcvpc/mavlink/time_sync.hpp"

namespace pcvpc::mavlink {
namespace {

constexpr std::int64_t kOffsetUs = 1700000000123456;  // stack − autopilot boot time [us]
constexpr std::int64_t kT = kOffsetUs + 5000000;      // the autopilot booted 5 s ago [us]

/// One round trip: request at t, reply stamped by the autopilot after `up_us`, back after
/// `down_us`. Returns whether the reply was used.
bool roundTrip(TimeSync& ts, std::int64_t t, std::int64_t up_us, std::int64_t down_us,
               std::int64_t offset_us = kOffsetUs) {
  const std::int64_t ts1 = ts.request(t);
  const std::int64_t tc1 = (t + up_us - offset_us) * 1000;
  return ts.reply(tc1, ts1, t + up_us + down_us);
}

TEST(MavlinkTimeSync, SymmetricDelaysGiveTheOffsetExactly) {
  TimeSync ts(10000000, 100000);
  EXPECT_FALSE(ts.valid());
  EXPECT_FALSE(ts.toStack(5).has_value());
  ASSERT_TRUE(roundTrip(ts, kT, 400, 400));
  EXPECT_TRUE(ts.valid());
  EXPECT_EQ(ts.offsetUs(), kOffsetUs);
  EXPECT_EQ(ts.uncertaintyUs(), 400);
  EXPECT_EQ(*ts.toStack(2000000), 2000000 + kOffsetUs);  // autopilot 2 s after boot
}

TEST(MavlinkTimeSync, TheShortestRoundTripWinsAndBoundsTheError) {
  // Asymmetric random delays (a queue on the way back), one quick exchange among them.
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> up(200, 3000), down(200, 30000);
  TimeSync ts(10000000, 100000);
  std::int64_t t = kT;
  for (int i = 0; i < 15; ++i, t += 500000) roundTrip(ts, t, up(rng), down(rng));
  roundTrip(ts, t, 150, 350);  // rtt 500 us
  t += 500000;
  for (int i = 0; i < 3; ++i, t += 500000) roundTrip(ts, t, up(rng), down(rng));
  EXPECT_EQ(ts.uncertaintyUs(), 250);
  // The midpoint of that exchange is 100 us off (up 150, down 350): within its ±250.
  EXPECT_EQ(ts.offsetUs() - kOffsetUs, 100);
  EXPECT_LE(std::llabs(ts.offsetUs() - kOffsetUs), ts.uncertaintyUs());
  // Once that exchange is older than the window, the best of the rest takes over, still bounded.
  for (int i = 0; i < 25; ++i, t += 500000) roundTrip(ts, t, up(rng), down(rng));
  EXPECT_GT(ts.uncertaintyUs(), 250);
  EXPECT_LE(std::llabs(ts.offsetUs() - kOffsetUs), ts.uncertaintyUs());
}

TEST(MavlinkTimeSync, AnAutopilotRebootRestartsTheEstimate) {
  TimeSync ts(10000000, 100000);
  roundTrip(ts, kT, 300, 300);
  roundTrip(ts, kT + 500000, 300, 300);
  EXPECT_EQ(ts.offsetUs(), kOffsetUs);
  // The autopilot rebooted: its clock restarted, 3 s further behind the stack's.
  roundTrip(ts, kT + 1000000, 2000, 2000, kOffsetUs + 3000000);
  EXPECT_EQ(ts.resets(), 1);
  EXPECT_EQ(ts.offsetUs(), kOffsetUs + 3000000);  // the new clock, not the old faster exchange
}

TEST(MavlinkTimeSync, RepliesThatCannotBeOursAreNotUsed) {
  TimeSync ts(10000000, 50000);
  ts.request(kT);
  EXPECT_FALSE(ts.reply(5000, 999999999, kT + 1000));       // a ts1 never sent
  EXPECT_FALSE(roundTrip(ts, kT + 1000000, 40000, 40000));  // rtt 80 ms > 50 ms
  const std::int64_t ts1 = ts.request(kT + 2000000);
  EXPECT_FALSE(ts.reply(1000, ts1, kT + 1999000));  // received before it was sent
  EXPECT_FALSE(ts.valid());
  EXPECT_EQ(ts.rejected(), 3);
}

}  // namespace
}  // namespace pcvpc::mavlink
