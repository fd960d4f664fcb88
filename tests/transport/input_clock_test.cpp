// The message clock (--clock message, InputClockRunner): a flight's log played into a live node.
// Each input is handed over at its own time (not the previous input's), ticks its time passes run
// before it, a detection goes in at its ready time (never before the clock), and what the node
// drops moves no clock. A fake node records what it was
// handed, so every expectation is the schedule written out by hand.
#include <gtest/gtest.h>

#include <optional>
#include <string>
#include <vector>

#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"
#include "pcvpc/transport/input_clock.hpp"
#include "sample_messages.hpp"

namespace pcvpc::transport {
namespace {

/// Accepts IMU and TAG whose utime passes the receiver check and is after the previous one of its
/// channel; a TAG is ready at its processed_utime.
class RecordingNode : public Node {
 public:
  struct Event {
    std::string what;  // channel, or "tick"
    std::int64_t utime;
    std::int64_t now;
    bool operator==(const Event& o) const {
      return what == o.what && utime == o.utime && now == o.now;
    }
  };
  std::string name() const override { return "recording"; }
  std::vector<std::string> inputChannels() const override { return {kImu, kTag}; }
  void receive(const std::string& channel, const void* data, int size, std::int64_t now_utime,
               Publisher&) override {
    std::optional<std::int64_t> u;
    if (channel == kImu) {
      if (auto m = decodeChecked<imu_t>(data, size, now_utime, &counters_)) u = m->utime;
    } else if (auto m = decodeChecked<tag_detection_t>(data, size, now_utime, &counters_)) {
      u = m->utime;
    }
    if (!u) return;
    events.push_back({channel, *u, now_utime});
  }
  std::int64_t tickPeriodUs() const override { return 10000; }
  void tick(std::int64_t now_utime, Publisher&) override {
    events.push_back({"tick", now_utime, now_utime});
  }
  const InputCounters& counters() const override { return counters_; }
  void useInputClock() override { ++input_clock_calls; }
  std::optional<std::int64_t> inputReadyUtime(const std::string& channel, const void* data,
                                              int size) const override {
    if (channel != kTag) return std::nullopt;
    InputCounters scratch;
    const auto m = decodeChecked<tag_detection_t>(data, size, kNoReceiverClock, &scratch);
    if (!m) return std::nullopt;
    return m->processed_utime;
  }

  std::vector<Event> events;
  int input_clock_calls = 0;

 private:
  InputCounters counters_;
};

constexpr std::int64_t kT0 = 1'700'000'000'000'000;

std::vector<std::uint8_t> imuAt(std::int64_t utime) {
  imu_t m = test::sampleImu(0);
  m.utime = utime;
  return test::encode(m);
}

std::vector<std::uint8_t> tagAt(std::int64_t utime, std::int64_t processed_utime) {
  tag_detection_t m = test::sampleTag(0);
  m.utime = utime;
  m.processed_utime = processed_utime;
  return test::encode(m);
}

void arrive(InputClockRunner& r, const std::string& channel, const std::vector<std::uint8_t>& b) {
  r.arrive(channel, b.data(), static_cast<int>(b.size()));
}

using E = RecordingNode::Event;

TEST(InputClock, EachInputIsHandedOverAtItsOwnTimeAfterTheTicksItsTimePasses) {
  RecordingNode node;
  RecordingPublisher out;
  InputClockRunner r(node, out);
  EXPECT_EQ(node.input_clock_calls, 1);
  EXPECT_FALSE(r.started());
  for (const std::int64_t dt : {0, 5000, 10000, 15000, 25000}) arrive(r, kImu, imuAt(kT0 + dt));
  // A live node handles an input after its stamp: at the stamp, not at the previous input's
  // time. The ticks (10 ms from the first input) that a stamp reaches run before that input.
  const std::vector<E> expected = {{kImu, kT0, kT0},
                                   {kImu, kT0 + 5000, kT0 + 5000},
                                   {"tick", kT0 + 10000, kT0 + 10000},
                                   {kImu, kT0 + 10000, kT0 + 10000},
                                   {kImu, kT0 + 15000, kT0 + 15000},
                                   {"tick", kT0 + 20000, kT0 + 20000},
                                   {kImu, kT0 + 25000, kT0 + 25000}};
  EXPECT_EQ(node.events, expected);
  EXPECT_EQ(r.now(), kT0 + 25000);
}

TEST(InputClock, ADetectionIsHandedOverAtItsReadyTimeButNeverBeforeTheClock) {
  // Perception had the frame of kT0 + 3 ms ready at kT0 + 4.5 ms (its compute time): the node in
  // flight got it then, after the IMU sample of kT0 and before the one of kT0 + 5 ms.
  RecordingNode node;
  RecordingPublisher out;
  InputClockRunner r(node, out);
  arrive(r, kImu, imuAt(kT0));
  arrive(r, kTag, tagAt(kT0 + 3000, kT0 + 4500));
  EXPECT_EQ(node.events.back(), (E{kTag, kT0 + 3000, kT0 + 4500}));
  EXPECT_EQ(r.now(), kT0 + 4500);
  // Played faster, the next detection arrives after samples it preceded in flight: handed over
  // at the clock's time, which never goes back.
  for (const std::int64_t dt : {5000, 10000, 15000, 20000}) arrive(r, kImu, imuAt(kT0 + dt));
  arrive(r, kTag, tagAt(kT0 + 36000 - 20000, kT0 + 18000));
  EXPECT_EQ(node.events.back(), (E{kTag, kT0 + 16000, kT0 + 20000}));
  EXPECT_EQ(r.now(), kT0 + 20000);
}

TEST(InputClock, WhatTheNodeDropsMovesNoClockAndFarStampsAreJudgedAtTheClock) {
  RecordingNode node;
  RecordingPublisher out;
  InputClockRunner r(node, out);
  arrive(r, kImu, imuAt(kT0));
  // 5 s ahead: not a time the clock can take; handed over at the clock, the node drops it.
  arrive(r, kImu, imuAt(kT0 + 5'000'000));
  EXPECT_EQ(node.counters().dropped_clock, 1);
  EXPECT_EQ(r.now(), kT0);
  // A payload that is no message at all: handed over at the clock and dropped, no time moves.
  const std::vector<std::uint8_t> junk = {1, 2, 3};
  arrive(r, kImu, junk);
  EXPECT_EQ(r.now(), kT0);
  arrive(r, kImu, imuAt(kT0 + 5000));
  EXPECT_EQ(node.events.back(), (E{kImu, kT0 + 5000, kT0 + 5000}));
  EXPECT_EQ(r.now(), kT0 + 5000);
  EXPECT_EQ(node.events.size(), 2u);  // no tick: 10 ms have not passed
}

}  // namespace
}  // namespace pcvpc::transport
