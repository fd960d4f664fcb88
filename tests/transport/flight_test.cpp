// One flight per bus: the flight id sits at bytes 16..23 of every type (pinned by decoding what
// the stamping publisher wrote), the gate drops another flight's inputs and can be captured by
// nothing once configured, and an unconfigured node joins only a flight that streams.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/flight.hpp"
#include "pcvpc/transport/hygiene.hpp"
#include "sample_messages.hpp"

namespace pcvpc::transport {
namespace {

constexpr FlightId kA = 0x1122334455667788;
constexpr FlightId kB = 42;

// Stamps an encoding of `m` with kA through the publisher and decodes it back: the id is the
// decoded field, nothing else changed.
template <class Msg>
void expectStampedField(const Msg& m) {
  RecordingPublisher rec;
  FlightStampingPublisher pub(rec, kA);
  pub.publish("X", m);
  ASSERT_EQ(rec.records.size(), 1u);
  auto& bytes = rec.records[0].data;
  InputCounters c;
  const auto d = decodeChecked<Msg>(bytes.data(), static_cast<int>(bytes.size()), kNoReceiverClock,
                                    &c);
  ASSERT_TRUE(d.has_value()) << Msg::getTypeName();
  EXPECT_EQ(d->flight_id, kA) << Msg::getTypeName();
  EXPECT_EQ(d->utime, m.utime) << Msg::getTypeName();
  EXPECT_EQ(peekFlightId(bytes.data(), static_cast<int>(bytes.size())), kA);
  // Everything but bytes 16..23 is what the node encoded.
  Msg back = *d;
  back.flight_id = m.flight_id;
  EXPECT_EQ(test::encode(back), test::encode(m)) << Msg::getTypeName();
  // And the encoding of the sample itself holds its own id there.
  const auto plain = test::encode(m);
  EXPECT_EQ(peekFlightId(plain.data(), static_cast<int>(plain.size())), m.flight_id);
}

TEST(FlightId, TheStampingPublisherWritesTheFieldOfEveryType) {
  expectStampedField(test::sampleImu(1));
  expectStampedField(test::sampleVelocity(1));
  expectStampedField(test::sampleHeading(1));
  expectStampedField(test::sampleImage(1));
  expectStampedField(test::sampleTag(1));
  expectStampedField(test::sampleEstimate(1));
  expectStampedField(test::sampleControl(1));
  expectStampedField(test::samplePlan(1));
  expectStampedField(test::sampleReference(1));
  expectStampedField(test::sampleTruth(1));
  expectStampedField(test::sampleStatus(1));
  expectStampedField(test::sampleHealth(1));
}

TEST(FlightId, CheckedStampReadsUtimeAndIdOfValidPayloadsOnly) {
  const auto b = test::encode(test::sampleImu(3));
  const auto st = checkedStamp(kImu, b.data(), static_cast<int>(b.size()));
  ASSERT_TRUE(st.has_value());
  EXPECT_EQ(st->utime, 1003);
  EXPECT_EQ(st->flight_id, test::kSampleFlightId + 3);
  EXPECT_FALSE(checkedStamp(kVelocity, b.data(), static_cast<int>(b.size())));  // wrong type
  EXPECT_FALSE(checkedStamp(kImu, b.data(), static_cast<int>(b.size()) - 1));   // truncated
  EXPECT_FALSE(checkedStamp("OTHER", b.data(), static_cast<int>(b.size())));
}

TEST(FlightId, ResolvedFromTheFlagElseTheEnvironment) {
  ::unsetenv(kFlightIdEnv);
  EXPECT_EQ(resolveFlightId(0), kNoFlight);
  EXPECT_EQ(resolveFlightId(7), 7);
  ::setenv(kFlightIdEnv, "123456789012", 1);
  EXPECT_EQ(resolveFlightId(0), 123456789012);
  EXPECT_EQ(resolveFlightId(7), 7);  // the flag wins
  ::setenv(kFlightIdEnv, "12x", 1);
  EXPECT_THROW(resolveFlightId(0), std::invalid_argument);
  ::unsetenv(kFlightIdEnv);
  EXPECT_NE(randomFlightId(), kNoFlight);
  EXPECT_NE(flightIdFromSeed(4), flightIdFromSeed(5));
  EXPECT_GT(flightIdFromSeed(0), 0);
}

std::vector<std::uint8_t> imuOf(FlightId id, std::int64_t utime) {
  imu_t m = test::sampleImu(1);
  m.flight_id = id;
  m.utime = utime;
  return test::encode(m);
}

FlightGate::Verdict admit(FlightGate& g, const std::vector<std::uint8_t>& b, std::int64_t now) {
  const auto st = checkedStamp(kImu, b.data(), static_cast<int>(b.size()));
  return g.admit(b.data(), static_cast<int>(b.size()),
                 st ? std::optional<FlightId>(st->flight_id) : std::nullopt, now);
}

TEST(FlightGate, AConfiguredNodeDropsEveryOtherFlightAndIsNeverCaptured) {
  FlightGate g(kA);
  using V = FlightGate::Verdict;
  std::int64_t now = 1'000'000;
  for (int i = 0; i < 2000; ++i, now += 5000) {  // 10 s of another stack streaming at 200 Hz
    EXPECT_EQ(admit(g, imuOf(kB, now), now), V::kForeign);
  }
  EXPECT_EQ(admit(g, imuOf(kA, now), now), V::kDeliver);
  EXPECT_EQ(admit(g, imuOf(kNoFlight, now), now), V::kForeign);  // an unjoined node's output
  EXPECT_EQ(g.id(), kA);
  const std::uint8_t short_payload[10] = {};
  EXPECT_EQ(g.admit(short_payload, 10, std::nullopt, now), V::kDeliver);  // the decode drops it
}

TEST(FlightGate, AnUnconfiguredNodeJoinsOnlyAFlightThatStreams) {
  using V = FlightGate::Verdict;
  {
    // Ten votes, but within 0.45 s: not yet; the 11th past 0.5 s joins and is delivered.
    FlightGate g;
    std::int64_t now = 1'000'000;
    for (int i = 0; i < 10; ++i, now += 50000) EXPECT_EQ(admit(g, imuOf(kA, now), now), V::kUnjoined);
    now += 10000;
    EXPECT_EQ(admit(g, imuOf(kA, now), now), V::kDeliver);
    EXPECT_TRUE(g.justJoined());
    EXPECT_EQ(g.id(), kA);
    EXPECT_EQ(admit(g, imuOf(kB, now), now), V::kForeign);
  }
  {
    // A handful of stray messages over a minute never wins; nor does id 0, nor invalid payloads.
    FlightGate g;
    std::int64_t now = 1'000'000;
    for (int i = 0; i < 60; ++i, now += 1'000'000) {
      EXPECT_EQ(admit(g, imuOf(kB, now), now), V::kUnjoined);
    }
    for (int i = 0; i < 400; ++i, now += 5000) {
      EXPECT_EQ(admit(g, imuOf(kNoFlight, now), now), V::kUnjoined);
      auto bad = imuOf(kB, now);
      bad.pop_back();
      EXPECT_EQ(admit(g, bad, now), V::kUnjoined);
    }
    EXPECT_FALSE(g.joined());
  }
}

}  // namespace
}  // namespace pcvpc::transport
