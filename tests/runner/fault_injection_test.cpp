// Faults the lockstep runner injects: malformed messages on the bus and a burst of solver
// failures. The flood's oracle is a flight without it: every malformed message must be dropped by
// every receiver without a trace in what the vehicle does. The burst's is the controller's own
// MPC_PLAN failure counter.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "pcvpc/controller/controller_node.hpp"
#include "pcvpc/runner/fault_injection.hpp"
#include "pcvpc/runner/trial.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"

namespace pcvpc::runner {
namespace {

template <class Msg>
bool accepted(const std::vector<std::uint8_t>& b, std::int64_t now) {
  transport::InputCounters c;
  return transport::decodeChecked<Msg>(b.data(), static_cast<int>(b.size()), now, &c).has_value();
}

/// The receive check of a flight channel's type (the same one every node runs).
bool acceptedOn(const std::string& ch, const std::vector<std::uint8_t>& b, std::int64_t now) {
  using namespace transport;
  if (ch == kImu) return accepted<imu_t>(b, now);
  if (ch == kVelocity) return accepted<velocity_t>(b, now);
  if (ch == kHeading) return accepted<heading_t>(b, now);
  if (ch == kCamera) return accepted<image_t>(b, now);
  if (ch == kTag) return accepted<tag_detection_t>(b, now);
  if (ch == kStateEstimate) return accepted<state_estimate_t>(b, now);
  if (ch == kControl) return accepted<control_cmd_t>(b, now);
  if (ch == kMpcPlan) return accepted<mpc_plan_t>(b, now);
  if (ch == kReference) return accepted<reference_t>(b, now);
  if (ch == kSimStatus) return accepted<sim_status_t>(b, now);
  if (ch == kNodeHealth) return accepted<node_health_t>(b, now);
  ADD_FAILURE() << "not a flight channel: " << ch;
  return true;
}

TEST(MalformedMessages, EveryFlightChannelGetsPayloadsNoReceiverAccepts) {
  MalformedMessages m(3);
  const std::int64_t now = 1'000'000'000;
  std::map<std::string, int> per_channel;
  for (int k = 0; k < 11 * 200; ++k) {
    const auto [ch, b] = m.next(now + k);
    ++per_channel[ch];
    EXPECT_FALSE(acceptedOn(ch, b, now + k)) << ch << " #" << k;
    EXPECT_LE(b.size(), 2048u) << ch;
    EXPECT_GE(b.size(), 8u) << ch;  // the fingerprint is kept: the type's own decoder sees it
  }
  const std::set<std::string> expected = {
      transport::kImu,       transport::kVelocity,      transport::kHeading,   transport::kCamera,
      transport::kTag,       transport::kStateEstimate, transport::kControl,   transport::kMpcPlan,
      transport::kReference, transport::kSimStatus,     transport::kNodeHealth};
  ASSERT_EQ(per_channel.size(), expected.size());
  for (const auto& [ch, n] : per_channel) {
    EXPECT_TRUE(expected.count(ch)) << ch;
    EXPECT_EQ(n, 200) << ch;
  }
  // All three ways of breaking a message occur, and length lies make up a good share.
  const auto& t = m.tally();
  EXPECT_EQ(t.total(), 11 * 200);
  EXPECT_GT(t.lying, 11 * 200 / 5);
  EXPECT_GT(t.truncated, 11 * 200 / 5);
  EXPECT_GT(t.flipped, 11 * 200 / 10);
}

/// A short gate reach (5 s of mission after the arming allowance), optionally with a fault.
TrialConfig shortGateReach() {
  TrialConfig c;
  c.mission = loadMission("gate_reach_3");
  c.mission.scenario.duration_s = sim::Scenario::kArmingS + 5.0;
  c.seed = 4;
  return c;
}

TEST(LockstepFlood, MalformedMessagesChangeNothingTheVehicleDoes) {
  const TrialOutcome plain = runTrial(shortGateReach());
  TrialConfig flooded = shortGateReach();
  flooded.floods.push_back(MessageFlood{1.0, 3.0, 800.0, 9});
  const TrialOutcome f = runTrial(flooded);
  EXPECT_EQ(f.flood_messages, 1600);
  EXPECT_EQ(plain.flood_messages, 0);
  // Same truth track sample for sample: not one malformed message got through to a node or the sim.
  const auto& a = plain.evaluator->track();
  const auto& b = f.evaluator->track();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].p_w, b[i].p_w) << "t = " << a[i].t_s;
    ASSERT_EQ(a[i].q_wb.coeffs(), b[i].q_wb.coeffs()) << "t = " << a[i].t_s;
  }
  // And the same judgement (solve times are wall-clock measurements, not compared).
  EXPECT_TRUE(f.summary.success) << f.summary.reason;
  EXPECT_EQ(plain.summary.frames, f.summary.frames);
  EXPECT_EQ(plain.summary.detections, f.summary.detections);
  EXPECT_EQ(plain.summary.time_to_converge_s, f.summary.time_to_converge_s);
  EXPECT_EQ(plain.summary.solver_failures, f.summary.solver_failures);
  EXPECT_EQ(plain.summary.sim_state, f.summary.sim_state);
  EXPECT_EQ(plain.controller_solves, f.controller_solves);
}

TEST(FailureBurstSolver, FailsExactlyTheBurstFromItsTimeOn) {
  const TrialOutcome plain = runTrial(shortGateReach());
  EXPECT_EQ(plain.summary.solver_failures, 0) << "the flight fails without the burst";
  for (const int count : {3, 10}) {
    TrialConfig c = shortGateReach();
    c.solver_failures = SolverFailureBurst{2.0, count};
    const TrialOutcome o = runTrial(c);
    // MPC_PLAN.failures counts consecutive failures: it peaks at the burst's length.
    EXPECT_EQ(o.summary.solver_failures, count);
    // Up to the burst the flight is the plain one.
    const auto& a = plain.evaluator->track();
    const auto& b = o.evaluator->track();
    for (std::size_t i = 0; i < std::min(a.size(), b.size()) && a[i].t_s < 1.9; ++i)
      ASSERT_EQ(a[i].p_w, b[i].p_w) << "t = " << a[i].t_s;
  }
  TrialConfig baseline = shortGateReach();
  baseline.solver_failures = SolverFailureBurst{2.0, 10};
  baseline.controller_factory = [](const controller::ControllerParams& p) {
    return std::make_unique<controller::ControllerNode>(p);
  };
  EXPECT_THROW(runTrial(baseline), std::invalid_argument);
}

}  // namespace
}  // namespace pcvpc::runner
