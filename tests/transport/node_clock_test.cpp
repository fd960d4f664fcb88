// NodeClock: a wall-clock step of ±10 s while a node runs changes nothing of its time (oracle:
// the monotonic source it was given), and the LCM process runner ticks and stamps on it.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <thread>
#include <vector>

#include "pcvpc/transport/lcm_binding.hpp"
#include "pcvpc/transport/node_clock.hpp"

namespace pcvpc::transport {
namespace {

// A wall clock that an operator steps, and a monotonic clock that only advances.
struct FakeClocks {
  std::int64_t mono = 42;                     // arbitrary origin [us]
  std::int64_t wall = 1'700'000'000'000'000;  // CLOCK_REALTIME-like [us]
  void advance(std::int64_t us) {
    mono += us;
    wall += us;
  }
  NodeClock clock() {
    return NodeClock([this] { return wall; }, [this] { return mono; });
  }
};

TEST(NodeClock, StartsAtTheWallClockAndIgnoresItsStepsAfterwards) {
  FakeClocks c;
  const std::int64_t start = c.wall;
  const NodeClock clock = c.clock();
  EXPECT_EQ(clock.now(), start);
  std::int64_t previous = clock.now();
  for (int i = 1; i <= 300; ++i) {  // 3 s in 10 ms steps; the wall clock jumps twice
    c.advance(10000);
    if (i == 100) c.wall -= 10'000'000;  // stepped back 10 s
    if (i == 200) c.wall += 20'000'000;  // then 20 s forward
    const std::int64_t now = clock.now();
    EXPECT_EQ(now - previous, 10000) << i;  // the monotonic source's advance, nothing else
    EXPECT_EQ(now, start + 10000 * i) << i;
    previous = now;
  }
  // A node started after the steps takes the wall clock as it is then.
  EXPECT_EQ(c.clock().now(), c.wall);
}

// Records the times it is ticked at; asks the runner to stop after `ticks_wanted`.
class TickRecorder : public Node {
 public:
  TickRecorder(FakeClocks* clocks, volatile bool* stop) : clocks_(clocks), stop_(stop) {}
  std::string name() const override { return "tick_recorder"; }
  std::vector<std::string> inputChannels() const override { return {}; }
  void receive(const std::string&, const void*, int, std::int64_t, Publisher&) override {}
  std::int64_t tickPeriodUs() const override { return 2000; }
  void tick(std::int64_t now_utime, Publisher&) override {
    ticks.push_back(now_utime);
    clocks_->wall -= 10'000'000;  // the wall clock steps back 10 s at every tick
    clocks_->advance(2000);       // the monotonic clock advances a period
    if (ticks.size() == 20) *stop_ = true;
  }
  const InputCounters& counters() const override { return counters_; }
  std::vector<std::int64_t> ticks;

 private:
  FakeClocks* clocks_;
  volatile bool* stop_;
  InputCounters counters_;
};

TEST(NodeClock, TheProcessRunnerTicksOnTheNodeClockThroughWallClockSteps) {
  // memq:// is LCM's in-process provider: no sockets, nothing leaves the process.
  FakeClocks c;
  const std::int64_t start = c.wall;
  NodeClock clock = c.clock();
  volatile bool stop = false;
  TickRecorder node(&c, &stop);
  RunOptions options;
  options.node_clock = &clock;
  options.stop = &stop;
  ASSERT_EQ(runNodeOverLcm(node, "memq://", options), 0);
  ASSERT_EQ(node.ticks.size(), 20u);
  // Each tick at the next period of the node's clock, although the wall clock went back 10 s
  // before each of them (the runner that scheduled on the wall clock never ticked again).
  for (std::size_t k = 0; k < node.ticks.size(); ++k) {
    EXPECT_EQ(node.ticks[k], start + 2000 * static_cast<std::int64_t>(k)) << k;
  }
}

// Shifts the node's clock by `shift_us` at its 5th tick, as a runner adopting its inputs' time
// base does; records the tick times and stops after 20 ticks.
class ShiftingTicker : public Node {
 public:
  ShiftingTicker(FakeClocks* clocks, NodeClock* clock, std::int64_t shift_us, volatile bool* stop)
      : clocks_(clocks), clock_(clock), shift_us_(shift_us), stop_(stop) {}
  std::string name() const override { return "shifting_ticker"; }
  std::vector<std::string> inputChannels() const override { return {}; }
  void receive(const std::string&, const void*, int, std::int64_t, Publisher&) override {}
  std::int64_t tickPeriodUs() const override { return 2000; }
  void tick(std::int64_t now_utime, Publisher&) override {
    ticks.push_back(now_utime);
    if (ticks.size() == 5) clock_->shift(shift_us_);
    clocks_->advance(2000);
    if (ticks.size() == 20) *stop_ = true;
  }
  const InputCounters& counters() const override { return counters_; }
  std::vector<std::int64_t> ticks;

 private:
  FakeClocks* clocks_;
  NodeClock* clock_;
  std::int64_t shift_us_;
  volatile bool* stop_;
  InputCounters counters_;
};

TEST(NodeClock, AShiftOfAnySizeRebasesTheTickTimerAndNeverStopsTheRunner) {
  for (const std::int64_t shift : {std::int64_t{-10'000'000}, std::int64_t{10'000'000},
                                   std::int64_t{-1'800'000'000'000'000},
                                   std::int64_t{1'800'000'000'000'000}}) {
    FakeClocks c;
    NodeClock clock = c.clock();
    volatile bool stop = false;
    ShiftingTicker node(&c, &clock, shift, &stop);
    RunOptions options;
    options.node_clock = &clock;
    options.stop = &stop;
    // A runner whose timer kept the old base would wait out the shift (or exit on a negative
    // wait): the watchdog ends such a run after 3 s of real time.
    std::thread watchdog([&stop] {
      for (int i = 0; i < 300 && !stop; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
      stop = true;
    });
    const int rc = runNodeOverLcm(node, "memq://", options);
    watchdog.join();
    EXPECT_EQ(rc, 0) << shift;
    ASSERT_EQ(node.ticks.size(), 20u) << shift;
    for (std::size_t k = 5; k < node.ticks.size(); ++k) {
      // On the shifted clock, a period apart (the first one at most a period after the shift).
      const std::int64_t d = node.ticks[k] - node.ticks[k - 1];
      if (k == 5) {
        EXPECT_GE(d, shift) << shift;
        EXPECT_LE(d, shift + 2000) << shift;
      } else {
        EXPECT_EQ(d, 2000) << shift << " tick " << k;
      }
    }
  }
}

TEST(NodeClock, ShiftAndReadingsSaturateInsteadOfOverflowing) {
  FakeClocks c;
  NodeClock clock = c.clock();
  clock.shift(INT64_MAX);
  EXPECT_EQ(clock.now(), INT64_MAX);
  c.advance(1000);
  EXPECT_EQ(clock.now(), INT64_MAX);
  clock.shift(INT64_MIN);
  clock.shift(INT64_MIN);
  EXPECT_EQ(clock.now(), INT64_MIN + 1000);  // saturated at the bottom, then advanced
  EXPECT_EQ(addSaturating(INT64_MAX, 1), INT64_MAX);
  EXPECT_EQ(subSaturating(INT64_MIN, 1), INT64_MIN);
  EXPECT_EQ(subSaturating(1, INT64_MIN), INT64_MAX);
}

}  // namespace
}  // namespace pcvpc::transport
