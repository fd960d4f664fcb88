// Wall-clock steps in flight. Oracle for a running stack: the same flight without the steps, bit
// for bit (every node's time comes from its monotonic NodeClock). Oracle for a node respawned
// after a step: the flight succeeds and the respawned node works on the stack's time base, as a
// respawn without a step does; without StartupTimeBase it refuses every input (receiver-clock
// check) and the mission is lost. The time base is voted by the node's checked inputs: a
// respawned node drops its inputs on the wrong base for the half second the vote takes, and no
// badly stamped message can move it.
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

TEST(StartupTimeBase, AdoptsOnlyAnOffsetThatStreamsConsistentlyForHalfASecond) {
  using V = transport::StartupTimeBase::Verdict;
  using B = transport::StartupTimeBase;
  constexpr std::int64_t kNow = 1'000'000'000'000;
  for (const std::int64_t off : {std::int64_t{0}, std::int64_t{-10'000'000},
                                 std::int64_t{10'000'000}, std::int64_t{-900'000'000'000}}) {
    // Inputs at 100 Hz with 2..9 ms of latency and a corrupted stamp among them: undecided until
    // ten agree over 0.5 s, then confirmed (no offset) or adopted (the least latency).
    B b;
    std::int64_t now = kNow;
    V v = V::kUndecided;
    int n = 0;
    for (; n < 200 && v == V::kUndecided; ++n, now += 10000) {
      const std::int64_t stamp = n == 3 ? now + 123'456'789 : now + off - 2000 - 1000 * (n % 8);
      v = b.observe(stamp, now);
      if (now - kNow < B::kSpanUs) {
        EXPECT_EQ(v, V::kUndecided) << off << " at " << n;
      }
    }
    EXPECT_EQ(v, off == 0 ? V::kConfirmed : V::kAdopted) << off;
    EXPECT_EQ(b.shiftUs(), off == 0 ? 0 : off - 2000) << off;
    EXPECT_EQ(n, 51) << off;  // the first input past 0.5 s decides
    EXPECT_EQ(b.observe(now + 50'000'000, now), v);  // settled: never moves again
  }
}

TEST(StartupTimeBase, StampsOfZeroOneMinusOneOrMaxNeverWin) {
  using V = transport::StartupTimeBase::Verdict;
  constexpr std::int64_t kNow = 1'700'000'000'000'000;
  transport::StartupTimeBase b;
  std::int64_t now = kNow;
  // 10 s of a sender stuck at each of these stamps, interleaved at 400 Hz.
  for (int i = 0; i < 4000; ++i, now += 2500) {
    const std::int64_t stamps[] = {0, 1, -1, INT64_MAX};
    EXPECT_EQ(b.observe(stamps[i % 4], now), V::kUndecided) << i;
  }
  // A handful of consistent but stale stamps (an old log's) does not win either.
  for (int i = 0; i < 9; ++i, now += 100000) {
    EXPECT_EQ(b.observe(now - 3'600'000'000, now), V::kUndecided);
  }
  EXPECT_FALSE(b.settled());
  // The stack's own inputs then settle it where it is.
  V v = V::kUndecided;
  for (int i = 0; i < 100 && v == V::kUndecided; ++i, now += 10000) v = b.observe(now - 3000, now);
  EXPECT_EQ(v, V::kConfirmed);
  EXPECT_EQ(b.shiftUs(), 0);
}

TEST(StartupTimeBase, ANodeRespawnedIntoBadlyStampedMessagesKeepsItsClockAndFlies) {
  // The respawned node hears, before and among its first valid inputs, well-formed messages
  // stamped 0, 1 us, -1 and INT64_MAX on every channel (20 kHz for 0.2 s). Its clock must stay
  // on the stack's base: the flight succeeds.
  for (const char* node : {"perception", "estimator", "controller"}) {
    TrialConfig c = gateReach(8.0);
    c.restarts = {NodeRestart{node, 7.0, 0.1}};
    MessageFlood f;
    f.t0_s = 7.09;
    f.t1_s = 7.3;
    f.rate_hz = 20000.0;
    f.bad_stamps = true;
    c.floods = {f};
    const Recorded r = fly(c);
    EXPECT_EQ(r.outcome.restarts, 1) << node;
    EXPECT_GT(r.outcome.flood_messages, 4000) << node;
    EXPECT_TRUE(r.outcome.summary.success) << node << ": " << r.outcome.summary.reason;
    EXPECT_EQ(r.outcome.summary.sim_state, "finished") << node;
  }
}

}  // namespace
}  // namespace pcvpc::runner
