// Gates at any pose, flown on the lockstep runner (deterministic): the landmark-frame objective
// holds the goal on the gate normal (within 0.10 m and 2° over the last 3 s, converged within
// 15 s) for every gate yaw of the sweep from every Table I start; the paper's formulation with the
// matching reference heading stops on the circle at the wrong place for a yawed gate; and the
// estimator's fused tag orientation q_ct follows the truth R_cb R_bw R_wl in flight.
#include <gtest/gtest.h>

#include <cmath>
#include <iterator>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "pcvpc/evaluation/report.hpp"
#include "pcvpc/evaluation/verdict.hpp"
#include "pcvpc/experiments/gate_any_pose.hpp"
#include "pcvpc/experiments/parallel_trials.hpp"
#include "pcvpc/model/quaternion.hpp"
#include "pcvpc/sim/truth_channel.hpp"
#include "pcvpc/state_estimate_t.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"
#include "pcvpc/truth_t.hpp"

namespace pcvpc::experiments {
namespace {

constexpr double kDeg = M_PI / 180.0;

sim::Scenario tableI(int start) { return sim::loadScenario("gate_reach_" + std::to_string(start)); }

int jobs() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

TEST(GateAnyPose, YawedGateGeometryIsTheTableIStartRotatedAboutTheGate) {
  const sim::Scenario s0 = tableI(1);
  const sim::Scenario s = yawedGate(s0, 30.0 * kDeg);
  EXPECT_NEAR((s.initial.p_w - s.landmark.p_w).norm(), (s0.initial.p_w - s0.landmark.p_w).norm(),
              1e-12);
  EXPECT_NEAR(model::yawOf(s.initial.q_wb) - model::yawOf(s0.initial.q_wb), 30.0 * kDeg, 1e-12);
  EXPECT_NEAR(s.mission.gate_yaw_rad, 30.0 * kDeg, 1e-12);
  // The tag normal (z_L, into the tag) is turned by the same angle; the goal lies 2 m in front of
  // the tag along it (camera offset aside).
  const model::Vec3 z = s.landmark.q_wl * model::Vec3::UnitZ();
  EXPECT_NEAR(std::atan2(z.y(), z.x()), 30.0 * kDeg, 1e-12);
  const runner::TrialConfig c = gatePoseTrial(runner::StackParams(), s, true, 1);
  const model::Quat q_wb(Eigen::AngleAxisd(30.0 * kDeg, model::Vec3::UnitZ()));
  const model::CameraMount mount;
  const model::Vec3 p_c = (q_wb * mount.q_bc).conjugate() *
                          (s.landmark.p_w - c.mission.eval.goal_p_w - q_wb * mount.p_cb_b);
  EXPECT_LT((p_c - model::Vec3(0, 0, 2.0)).norm(), 1e-9);
  EXPECT_TRUE(c.stack.controller.ocp.landmark_orientation_objective);
}

TEST(GateAnyPose, LandmarkFrameHoldsTheGoalOnTheNormalForEveryGateYawAndStart) {
  // Stricter than the criterion's 15 s, to keep the test short: converged within 8 s (arming,
  // 1.6–2.1 s after the start, included) and held over the last 3 s of an 11 s flight
  // (pcvpc_experiment gate-any-pose flies the full 18 s).
  std::vector<runner::TrialConfig> configs;
  for (const double yaw : gateYawsDeg()) {
    for (int start = 1; start <= 5; ++start) {
      runner::TrialConfig c =
          gatePoseTrial(runner::StackParams(), yawedGate(tableI(start), yaw * kDeg), true, 1);
      c.mission.eval.converge_time_limit_s = 8.0;
      c.mission.scenario.duration_s = 11.0;
      configs.push_back(c);
    }
  }
  ASSERT_EQ(configs.size(), 35u);
  const std::vector<runner::TrialOutcome> out = runTrials(configs, jobs(), "gate-any-pose");
  double worst_err = 0, worst_yaw = 0;
  std::optional<double> worst_ttc;
  for (std::size_t i = 0; i < configs.size(); ++i) {
    const GateHold h = judgeGateHold(configs[i], out[i]);
    const std::string what = configs[i].mission.scenario.name + " (" + out[i].summary.reason + ")";
    EXPECT_TRUE(h.success) << what << ": converged at " << evaluation::text(h.time_to_converge_s)
                           << " s, last 3 s error " << h.max_error_last_m << " m, yaw "
                           << h.max_yaw_error_last_deg << "°";
    worst_err = std::max(worst_err, h.max_error_last_m);
    worst_yaw = std::max(worst_yaw, h.max_yaw_error_last_deg);
    worst_ttc = evaluation::maxDefined(worst_ttc, h.time_to_converge_s);
  }
  std::cout << "35 flights: max error over the last 3 s " << worst_err << " m, max yaw error "
            << worst_yaw << " deg, latest convergence " << evaluation::text(worst_ttc) << " s\n";
}

TEST(GateAnyPose, PaperFormulationStopsAtTheWrongPlaceOnTheCircleOfAYawedGate) {
  // A gate yawed 30°, approached from straight ahead of it with the matching reference heading:
  // the paper's world-aligned virtual camera puts s* = 0 on the world x-axis through the tag, not
  // on the gate normal; the landmark-frame objective reaches the normal.
  const sim::Scenario s = yawedGate(tableI(3), 30.0 * kDeg);
  const std::vector<runner::TrialConfig> configs = {
      gatePoseTrial(runner::StackParams(), s, false, 1),
      gatePoseTrial(runner::StackParams(), s, true, 1)};
  const std::vector<runner::TrialOutcome> out = runTrials(configs, jobs(), "yawed-gate");
  const GateHold paper = judgeGateHold(configs[0], out[0]);
  const GateHold ours = judgeGateHold(configs[1], out[1]);
  EXPECT_FALSE(paper.success);
  EXPECT_GT(paper.final_error_m, 0.3);
  // Still on the 2 m circle around the tag: the right distance, the wrong place.
  const auto& truth = out[0].evaluator->track().back();
  EXPECT_NEAR(truth.d, 2.0, 0.15);
  EXPECT_TRUE(ours.success) << ours.max_error_last_m << " m";
  EXPECT_LT(ours.final_error_m, kHoldPositionM);
  std::cout << "gate yawed 30°: paper final error " << paper.final_error_m << " m, ours "
            << ours.final_error_m << " m\n";
}

TEST(GateAnyPose, FusedTagOrientationFollowsTheTruthInFlight) {
  // The estimate's q_ct against R_cb R_bw R_wl from SIM_TRUTH at the same instants (evaluation
  // reads the truth; the flight nodes never do), over a flight to a gate yawed −45°.
  runner::TrialConfig c =
      gatePoseTrial(runner::StackParams(), yawedGate(tableI(5), -45.0 * kDeg), true, 1);
  std::mutex mu;
  std::map<std::int64_t, model::Quat> truth_q_ct;
  struct Sample {
    std::int64_t utime;
    model::Quat q_ct;
    double sigma;
    bool valid;
  };
  std::vector<Sample> est;
  const model::Quat q_bc = c.stack.controller.camera_mount.q_bc.normalized();
  c.observer = [&](const std::string& ch, std::int64_t, const void* data, int size) {
    transport::InputCounters counters;
    if (ch == sim::kSimTruth) {
      const auto t =
          transport::decodeChecked<truth_t>(data, size, transport::kNoReceiverClock, &counters);
      if (!t) return;
      const model::Quat q = q_bc.conjugate() * model::fromWxyz(t->q_wb).conjugate() *
                            model::fromWxyz(t->landmark_q_wl);
      std::lock_guard<std::mutex> lock(mu);
      truth_q_ct[t->utime] = q.normalized();
    } else if (ch == transport::kStateEstimate) {
      const auto e = transport::decodeChecked<state_estimate_t>(
          data, size, transport::kNoReceiverClock, &counters);
      if (!e) return;
      std::lock_guard<std::mutex> lock(mu);
      est.push_back({e->utime, model::fromWxyz(e->q_ct), e->sigma_q_ct, e->orientation_valid != 0});
    }
  };
  const runner::TrialOutcome out = runner::runTrial(c);
  ASSERT_TRUE(judgeGateHold(c, out).success);
  int compared = 0, within_3_sigma = 0, within_1_sigma = 0;
  double worst_end_deg = 0.0, worst_deg = 0.0;
  const std::int64_t t_end = est.back().utime;
  for (const Sample& s : est) {
    // The truth at the estimate's instant: slerp between the 100 Hz samples around it.
    const auto hi = truth_q_ct.lower_bound(s.utime);
    if (!s.valid || hi == truth_q_ct.end() || hi == truth_q_ct.begin()) continue;
    const auto lo = std::prev(hi);
    const double w = static_cast<double>(s.utime - lo->first) /
                     static_cast<double>(std::max<std::int64_t>(1, hi->first - lo->first));
    const double err = s.q_ct.angularDistance(lo->second.slerp(w, hi->second));
    ++compared;
    within_3_sigma += err <= 3.0 * s.sigma;
    within_1_sigma += err <= s.sigma;
    worst_deg = std::max(worst_deg, err / kDeg);
    if (s.utime > t_end - 3000000) worst_end_deg = std::max(worst_end_deg, err / kDeg);
  }
  ASSERT_GT(compared, 500);
  EXPECT_GT(within_3_sigma, 0.95 * compared) << within_3_sigma << " of " << compared;
  EXPECT_LT(worst_end_deg, 1.0);  // near the goal (2 m), the tag's orientation to < 1°
  std::cout << "q_ct vs truth: " << compared << " estimates, " << within_3_sigma
            << " within 3σ, " << within_1_sigma << " within 1σ, worst " << worst_deg << "°, worst over the last 3 s " << worst_end_deg
            << "°\n";
}

}  // namespace
}  // namespace pcvpc::experiments
