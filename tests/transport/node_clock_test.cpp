// NodeClock: a wall-clock step of ±10 s while a node runs changes nothing of its time (oracle:
// the monotonic source it was given), and the LCM process runner ticks and stamps on it.
#include <gtest/gtest.h>

#include <cstdint>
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

}  // namespace
}  // namespace pcvpc::transport
