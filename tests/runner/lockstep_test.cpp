// Lockstep runner: determinism and latency modelling (the evaluator's own tests are in
// tests/evaluation/). The flights here (whole stack: simulator, camera,
// AprilTag, estimator, controller) also check that the true feature stays near the FOV bound the
// controller flies.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>

#include "pcvpc/controller/controller_node.hpp"
#include "pcvpc/estimator/estimator_node.hpp"
#include "pcvpc/evaluation/evaluator.hpp"
#include "pcvpc/model/camera.hpp"
#include "pcvpc/perception/perception_node.hpp"
#include "pcvpc/runner/log_io.hpp"
#include "pcvpc/runner/trial.hpp"
#include "pcvpc/sim/simulator.hpp"
#include "pcvpc/sim/truth_channel.hpp"
#include "pcvpc/transport/channels.hpp"

namespace pcvpc::runner {
namespace {

using evaluation::EvaluationSpec;
using evaluation::FlightEvaluator;
using evaluation::ImageBounds;
using evaluation::TrackPoint;

// How far the true feature (SIM_TRUTH s_true) may pass the controller's FOV bound [-], measured
// with the bound flown (|s_y| ≤ 0.65). The plan keeps the bound at its nodes; the real pitch still
// overshoots the planned one when a gate reach starts, because the first-order rate-loop lag of
// the model (ocp.rate_lag_s) is slower than the autopilot at first and faster later. Measured on
// gate reach 3 (seeds 7, 8; 1 ms controller latency): 0.019–0.029 past the bound.
constexpr double kTrueFeatureSlack = 0.04;
// With 40 ms controller latency (10× the default) the overshoot is 0.218 (s_y −0.868): the
// latency, not the rate loop, dominates there. The slack stays inside the image, whose edge is
// 0.242 past the bound (cy / fy = 239.5 / 268.5 = 0.892), so the check can fail while the tag is
// still in view.
constexpr double kTrueFeatureSlackSlowController = 0.23;

/// Whether the true feature of every SIM_TRUTH sample the evaluator saw lies within the flown FOV
/// bound (the evaluator's ImageBounds fov_min/fov_max: the OCP's s_min/s_max) widened by `slack`;
/// on failure names the worst sample, its value and the bound.
::testing::AssertionResult trueFeatureStaysNearFlownFov(const FlightEvaluator& e, double slack) {
  const ImageBounds& b = e.spec().image;
  double worst = -1e9;
  const TrackPoint* at = nullptr;
  for (const auto& p : e.track()) {
    const model::Vec2 s(p.s_x, p.s_y);
    const double excess = std::max((s - b.fov_max).maxCoeff(), (b.fov_min - s).maxCoeff()) - slack;
    if (excess > worst) {
      worst = excess;
      at = &p;
    }
  }
  if (at == nullptr) return ::testing::AssertionFailure() << "no truth samples";
  if (worst <= 0.0) return ::testing::AssertionSuccess();
  std::ostringstream o;
  o << "true feature at s = (" << at->s_x << ", " << at->s_y << ") at t " << at->t_s << " s is "
    << worst << " beyond the flown bound [" << b.fov_min.transpose() << "] .. ["
    << b.fov_max.transpose() << "] + " << slack;
  return ::testing::AssertionFailure() << o.str();
}

/// A short gate-reaching flight: its CONTROL payloads in order, and its outcome.
struct ShortFlight {
  std::vector<std::vector<std::uint8_t>> control;
  TrialOutcome outcome;
};

ShortFlight shortGateReach(std::uint64_t seed, double seconds) {
  TrialConfig tc;
  tc.mission = loadMission("gate_reach_3");
  // Seconds-long flights: arm at the first valid feature (arming_test waits for convergence).
  tc.stack.controller.arming.max_attitude_sigma_deg = 180.0;
  tc.mission.scenario.duration_s = seconds;
  tc.seed = seed;
  const std::string log = ::testing::TempDir() + "det_" + std::to_string(seed) + "_" +
                          std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
                          ".lcmlog";
  tc.log_path = log;
  ShortFlight f;
  f.outcome = runTrial(tc);
  readLog(log, [&](const std::string& ch, std::int64_t, const void* d, int n) {
    if (ch == transport::kControl) {
      const auto* p = static_cast<const std::uint8_t*>(d);
      f.control.emplace_back(p, p + n);
    }
  });
  std::filesystem::remove(log);
  return f;
}

TEST(Lockstep, SameSeedGivesAnIdenticalControlStream) {
  const ShortFlight a = shortGateReach(7, 2.0);
  const ShortFlight b = shortGateReach(7, 2.0);
  ASSERT_GT(a.control.size(), 20u);  // 20 Hz playback over (at least) the first second
  EXPECT_EQ(a.control, b.control);
  const ShortFlight c = shortGateReach(8, 2.0);  // other sensor noise → other commands
  EXPECT_NE(a.control, c.control);
  for (const ShortFlight* f : {&a, &c}) {
    EXPECT_TRUE(trueFeatureStaysNearFlownFov(*f->outcome.evaluator, kTrueFeatureSlack));
  }
}

TEST(Lockstep, ControllerLatencyDelaysItsInputs) {
  // With a large modelled controller latency the first command from a plan is published later.
  auto first_mpc_command = [](std::int64_t controller_us, double fov_slack) {
    TrialConfig tc;
    tc.mission = loadMission("gate_reach_3");
    // Seconds-long flights: arm at the first valid feature (arming_test waits for convergence).
    tc.stack.controller.arming.max_attitude_sigma_deg = 180.0;
    tc.mission.scenario.duration_s = 1.0;
    tc.stack.lockstep.latency.controller_us = controller_us;
    auto sim = std::make_unique<sim::Simulator>(tc.stack.sim, tc.mission.scenario, 1'000'000);
    std::vector<std::unique_ptr<transport::Node>> nodes;
    nodes.push_back(std::make_unique<perception::PerceptionNode>(tc.stack.perception));
    nodes.push_back(std::make_unique<estimator::EstimatorNode>(tc.stack.estimator));
    controller::ControllerParams cp = tc.stack.controller;
    cp.mission = tc.mission.mission;
    nodes.push_back(std::make_unique<controller::ControllerNode>(withModelledLatency(cp)));
    LockstepRunner runner(std::move(sim), std::move(nodes), tc.stack.lockstep);
    EvaluationSpec spec = tc.mission.eval;
    spec.image = ImageBounds::of(tc.stack.sim.camera, cp.ocp);  // the bound this controller flies
    FlightEvaluator evaluator(spec);
    std::int64_t first_plan = -1;
    runner.setObserver([&](const std::string& ch, std::int64_t t, const void* data, int size) {
      evaluator.observe(ch, t, data, size);
      if (ch == transport::kMpcPlan && first_plan < 0) first_plan = t;
    });
    runner.run(2'100'000);
    return std::make_pair(first_plan, trueFeatureStaysNearFlownFov(evaluator, fov_slack));
  };
  const auto [fast, fast_fov] = first_mpc_command(1000, kTrueFeatureSlack);
  const auto [slow, slow_fov] = first_mpc_command(40000, kTrueFeatureSlackSlowController);
  ASSERT_GT(fast, 0);
  ASSERT_GT(slow, 0);
  EXPECT_GE(slow - fast, 39000 - 1000);  // the plan is 39 ms later (±1 ms scheduler step)
  // Delayed inputs still keep the tag where the controller put it.
  EXPECT_TRUE(fast_fov) << "controller latency 1 ms";
  EXPECT_TRUE(slow_fov) << "controller latency 40 ms";
}

}  // namespace
}  // namespace pcvpc::runner
