// Wall-clock steps in flight. Oracle for a running stack: the same flight without the steps, bit
// for bit (every node's time comes from its monotonic NodeClock). Oracle for a node respawned
// after a step: the flight succeeds and the respawned node works on the stack's time base, as a
// respawn without a step does; without StartupTimeBase it refuses every input (receiver-clock
// check) and the mission is lost.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "pcvpc/runner/trial.hpp"
#include "pcvpc/sim/scenario.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/node_clock.hpp"

namespace pcvpc::runner {
namespace {

struct Recorded {
  TrialOutcome outcome;
  std::vector<std::vector<std::uint8_t>> controls;  // every CONTROL payload, in order
};

Recorded fly(TrialConfig c) {
  Recorded r;
  c.observer = [&r](const std::string& ch, std::int64_t, const void* d, int n) {
    if (ch != transport::kControl) return;
    const auto* p = static_cast<const std::uint8_t*>(d);
    r.controls.emplace_back(p, p + n);
  };
  r.outcome = runTrial(c);
  return r;
}

TrialConfig gateReach(double mission_s) {
  TrialConfig c;
  c.mission = loadMission("gate_reach_3");
  c.mission.scenario.duration_s = sim::Scenario::kArmingS + mission_s;
  c.seed = 4;
  return c;
}

TEST(WallClockStep, ARunningStackFliesExactlyAsWithoutTheSteps) {
  const Recorded plain = fly(gateReach(4.0));
  TrialConfig stepped = gateReach(4.0);
  stepped.wall_clock_steps = {{2.0, -10.0}, {3.5, 10.0}, {5.0, 0.5}};
  const Recorded s = fly(stepped);
  ASSERT_TRUE(plain.outcome.summary.success) << plain.outcome.summary.reason;
  ASSERT_GT(plain.controls.size(), 100u);
  ASSERT_EQ(s.controls.size(), plain.controls.size());
  for (std::size_t i = 0; i < plain.controls.size(); ++i) {
    ASSERT_EQ(s.controls[i], plain.controls[i]) << "CONTROL #" << i;  // utime included
  }
  EXPECT_EQ(s.outcome.summary.time_to_converge_s, plain.outcome.summary.time_to_converge_s);
}

TEST(WallClockStep, ANodeRespawnedAfterAStepJoinsTheStacksTimeBase) {
  // Respawned at 7 s, after the gate reach converged (≈ 5.0 s), 3.5 s after the step.
  struct Case {
    const char* node;
    double step_s;
  };
  for (const Case k : {Case{"perception", 10.0}, Case{"estimator", 10.0}, Case{"estimator", -10.0},
                       Case{"controller", -10.0}, Case{"controller", 0.5}}) {
    TrialConfig c = gateReach(8.0);
    c.wall_clock_steps = {{3.5, k.step_s}};
    c.restarts = {NodeRestart{k.node, 7.0}};
    const Recorded r = fly(c);
    EXPECT_EQ(r.outcome.restarts, 1) << k.node;
    EXPECT_TRUE(r.outcome.summary.success)
        << k.node << " after a " << k.step_s << " s step: " << r.outcome.summary.reason;
    EXPECT_EQ(r.outcome.summary.sim_state, "finished") << k.node;
  }
}

TEST(StartupTimeBase, ConfirmsAnAgreeingClockAndAdoptsAConsistentlyOffsetOne) {
  using V = transport::StartupTimeBase::Verdict;
  constexpr std::int64_t kNow = 1'000'000'000;
  {
    transport::StartupTimeBase b;
    EXPECT_EQ(b.observe(kNow - 30000, kNow), V::kDeliver);  // 30 ms of latency: agrees
    EXPECT_TRUE(b.settled());
    EXPECT_EQ(b.observe(kNow + 50'000'000, kNow), V::kDeliver);  // settled: never moves again
    EXPECT_EQ(b.shiftUs(), 0);
  }
  {
    // The node's clock 10 s ahead of its inputs (latencies 2..9 ms), one corrupted stamp.
    transport::StartupTimeBase b;
    const std::int64_t off = -10'000'000;
    EXPECT_EQ(b.observe(kNow + off - 5000, kNow), V::kHold);
    EXPECT_EQ(b.observe(kNow + 1000 + off - 9000, kNow + 1000), V::kHold);
    EXPECT_EQ(b.observe(kNow + 123'456'789, kNow + 2000), V::kHold);  // a bit flip
    EXPECT_EQ(b.observe(kNow + 3000 + off - 2000, kNow + 3000), V::kHold);
    EXPECT_EQ(b.observe(kNow + 4000 + off - 4000, kNow + 4000), V::kAdopted);
    EXPECT_EQ(b.shiftUs(), off - 2000);  // the freshest agreeing input: the least latency
    EXPECT_TRUE(b.settled());
  }
  {
    // Stamps that agree on nothing never move the clock; the window releases the oldest.
    transport::StartupTimeBase b;
    int released = 0;
    for (int i = 0; i < 20; ++i) {
      EXPECT_EQ(b.observe(kNow + (i + 1) * 3'000'000 * (i % 2 ? 1 : -1), kNow), V::kHold);
      released += b.releaseOldest() ? 1 : 0;
    }
    EXPECT_EQ(released, 20 - transport::StartupTimeBase::kInputs);
    EXPECT_FALSE(b.settled());
  }
}

}  // namespace
}  // namespace pcvpc::runner
