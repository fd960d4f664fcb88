// Gate reach under heading error, flown on the lockstep runner (deterministic), from Table I
// start 3 to the gate unyawed and yawed 30° (the start rotated with the gate). With a constant
// heading-sensor bias the estimated world is rotated by the bias: the paper's world-aligned
// virtual camera and reference heading then put the goal at the wrong place on the circle (even
// for the unyawed gate, which it reaches without the bias), while the landmark-frame objective
// defines it by the image (q_ct) and reaches the gate normal. With the heading stream dropped for
// the rest of the flight after arming, the estimator keeps publishing (FLAG_HEADING_STALE), no
// flight fails safe (heading alone stale keeps attitude and velocity observable), the
// landmark-frame objective converges, and the paper's formulation does as it does without the
// dropout (the world yaw barely drifts). Judged from SIM_TRUTH: 0.10 m of d* along the gate
// normal and the true yaw within 2° of it over the last 3 s.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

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
constexpr double kBiasDeg = 15.0;
constexpr double kDropoutT0 = 3.0;  // after arming (1.6–2.1 s after the start) [s]

int jobs() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

double wrapPi(double a) { return std::atan2(std::sin(a), std::cos(a)); }

enum class HeadingFault { kNone, kBias, kDropout };

/// Gate reach from Table I start 3 to the gate yawed gate_yaw_deg, the experiment's flight (20 s,
/// converged within 15 s), with the heading fault.
runner::TrialConfig flight(double gate_yaw_deg, bool landmark_objective, HeadingFault fault) {
  runner::TrialConfig c = gatePoseTrial(
      runner::StackParams(), yawedGate(sim::loadScenario("gate_reach_3"), gate_yaw_deg * kDeg),
      landmark_objective, 1);
  if (fault == HeadingFault::kBias) c.stack.sim.sensors.heading_bias_deg = kBiasDeg;
  if (fault == HeadingFault::kDropout) {
    sim::Dropout d;
    d.t0_s = kDropoutT0;
    d.t1_s = c.mission.scenario.duration_s + 1.0;  // the rest of the flight
    d.stream = "heading";
    c.mission.scenario.faults.dropouts.push_back(d);
  }
  return c;
}

std::string describe(const GateHold& h) {
  std::ostringstream o;
  o << "final error " << h.final_error_m << " m, last 3 s error ≤ " << h.max_error_last_m
    << " m, yaw error ≤ " << h.max_yaw_error_last_deg << "°, converged at "
    << evaluation::text(h.time_to_converge_s) << " s, success " << h.success;
  return o.str();
}

TEST(HeadingError, WithAFifteenDegreeBiasTheLandmarkFrameReachesTheNormalThePaperDoesNot) {
  // Without the bias the paper's formulation reaches the unyawed gate (Table I); with it the
  // estimated world, and with it the world-aligned goal, turns by the bias about the tag: about
  // 2 d* sin(7.5°) ≈ 0.5 m off, the true yaw off the normal by about the bias. For the gate
  // yawed 30° the bias adds to the paper's error of the yawed gate itself.
  const std::vector<runner::TrialConfig> configs = {
      flight(0, false, HeadingFault::kNone), flight(0, false, HeadingFault::kBias),
      flight(30, false, HeadingFault::kBias), flight(0, true, HeadingFault::kBias),
      flight(30, true, HeadingFault::kBias)};
  const std::vector<runner::TrialOutcome> out = runTrials(configs, jobs(), "heading-bias");
  std::vector<GateHold> h;
  for (std::size_t i = 0; i < configs.size(); ++i) h.push_back(judgeGateHold(configs[i], out[i]));
  EXPECT_TRUE(h[0].success) << describe(h[0]);  // the control: paper, no bias
  for (const int i : {1, 2}) {
    EXPECT_FALSE(h[i].success) << describe(h[i]);
    EXPECT_GT(h[i].final_error_m, 0.3) << configs[i].mission.scenario.name;
    EXPECT_GT(h[i].max_yaw_error_last_deg, 0.5 * kBiasDeg) << configs[i].mission.scenario.name;
    EXPECT_NEAR(out[i].evaluator->track().back().d, 2.0, 0.15);  // on the circle, wrong place
  }
  for (const int i : {3, 4}) {
    EXPECT_TRUE(h[i].success) << configs[i].mission.scenario.name << ": " << describe(h[i]) << " ("
                              << out[i].summary.reason << ")";
    EXPECT_LT(h[i].max_error_last_m, kHoldPositionM);
    EXPECT_LE(h[i].max_yaw_error_last_deg, kHoldYawDeg);
  }
  const char* what[] = {"paper, gate 0°, no bias", "paper, gate 0°, bias 15°",
                        "paper, gate 30°, bias 15°", "landmark frame, gate 0°, bias 15°",
                        "landmark frame, gate 30°, bias 15°"};
  for (std::size_t i = 0; i < configs.size(); ++i) {
    std::cout << what[i] << " (start 3): " << describe(h[i]) << "\n";
  }
}

TEST(HeadingError, AHeadingDropoutAfterArmingIsNoFailsafeAndTheLandmarkFrameConverges) {
  std::vector<runner::TrialConfig> configs = {
      flight(0, false, HeadingFault::kDropout), flight(30, false, HeadingFault::kDropout),
      flight(0, true, HeadingFault::kDropout), flight(30, true, HeadingFault::kDropout)};
  // The landmark-frame flight to the yawed gate, observed: every STATE_ESTIMATE (flags, q_wb,
  // q_ct) against SIM_TRUTH at the same instants (evaluation reads the truth; the flight nodes
  // never do).
  std::mutex mu;
  struct TruthSample {
    double yaw;
    model::Quat q_ct;
  };
  std::map<std::int64_t, TruthSample> truth;
  struct Sample {
    std::int64_t utime;
    std::int64_t flags;
    double yaw;
    model::Quat q_ct;
    bool orientation_valid;
  };
  std::vector<Sample> est;
  const model::Quat q_bc = configs[3].stack.controller.camera_mount.q_bc.normalized();
  configs[3].observer = [&](const std::string& ch, std::int64_t, const void* data, int size) {
    transport::InputCounters counters;
    if (ch == sim::kSimTruth) {
      const auto t =
          transport::decodeChecked<truth_t>(data, size, transport::kNoReceiverClock, &counters);
      if (!t) return;
      const model::Quat q_wb = model::fromWxyz(t->q_wb).normalized();
      const model::Quat q_ct =
          (q_bc.conjugate() * q_wb.conjugate() * model::fromWxyz(t->landmark_q_wl)).normalized();
      std::lock_guard<std::mutex> lock(mu);
      truth[t->utime] = {model::yawOf(q_wb), q_ct};
    } else if (ch == transport::kStateEstimate) {
      const auto e = transport::decodeChecked<state_estimate_t>(
          data, size, transport::kNoReceiverClock, &counters);
      if (!e) return;
      std::lock_guard<std::mutex> lock(mu);
      est.push_back({e->utime, e->flags, model::yawOf(model::fromWxyz(e->q_wb).normalized()),
                     model::fromWxyz(e->q_ct).normalized(), e->orientation_valid != 0});
    }
  };
  const std::vector<runner::TrialOutcome> out = runTrials(configs, jobs(), "heading-dropout");
  std::vector<GateHold> h;
  for (std::size_t i = 0; i < configs.size(); ++i) h.push_back(judgeGateHold(configs[i], out[i]));

  // Heading alone stale keeps attitude and velocity observable: no failsafe in any flight.
  for (std::size_t i = 0; i < configs.size(); ++i) {
    EXPECT_EQ(out[i].summary.failsafe_commands, 0) << configs[i].mission.scenario.name;
  }
  for (const int i : {2, 3}) {
    EXPECT_TRUE(h[i].success) << configs[i].mission.scenario.name << ": " << describe(h[i]) << " ("
                              << out[i].summary.reason << ")";
    EXPECT_LT(h[i].max_error_last_m, kHoldPositionM);
    EXPECT_LE(h[i].max_yaw_error_last_deg, kHoldYawDeg);
  }
  // As measured, the paper's formulation: the dropout alone does not move its goal (the world yaw
  // drifts by a fraction of a degree over the flight, below), so it still reaches the unyawed
  // gate, and it still misses the yawed one as without the dropout.
  EXPECT_TRUE(h[0].success) << describe(h[0]);
  EXPECT_FALSE(h[1].success) << describe(h[1]);
  EXPECT_GT(h[1].final_error_m, 0.3);

  // The estimator keeps publishing through the dropout, flagged heading-stale once the stall
  // timeout has passed, and its q_ct keeps following the truth; the world yaw, without its
  // measurement, drifts with the gyro's remaining bias.
  ASSERT_FALSE(est.empty());
  ASSERT_FALSE(truth.empty());
  const std::int64_t t_start = truth.begin()->first;
  auto since = [&](std::int64_t u) { return 1e-6 * static_cast<double>(u - t_start); };
  const double stall = configs[3].stack.estimator.heading_stall_timeout_s;
  const double t_end = since(truth.rbegin()->first);
  int in_dropout = 0, flagged = 0, compared = 0;
  double max_gap_s = 0, worst_q_ct_end_deg = 0, yaw_err_at_t0 = 0, yaw_err_max = 0, yaw_err_end = 0;
  std::int64_t prev = -1;
  for (const Sample& s : est) {
    const double t = since(s.utime);
    if (t > kDropoutT0 && prev >= 0) max_gap_s = std::max(max_gap_s, 1e-6 * (s.utime - prev));
    prev = s.utime;
    if (t > kDropoutT0 + stall + 0.1) {
      ++in_dropout;
      flagged += (s.flags & state_estimate_t::FLAG_HEADING_STALE) != 0;
    }
    const auto it = truth.lower_bound(s.utime);
    if (it == truth.end() || std::abs(it->first - s.utime) > 10000) continue;
    const double yaw_err = std::abs(wrapPi(s.yaw - it->second.yaw)) / kDeg;
    if (t <= kDropoutT0) yaw_err_at_t0 = yaw_err;
    if (t > kDropoutT0) yaw_err_max = std::max(yaw_err_max, yaw_err);
    yaw_err_end = yaw_err;
    if (s.orientation_valid && t > t_end - kHoldWindowS) {
      ++compared;
      worst_q_ct_end_deg =
          std::max(worst_q_ct_end_deg, s.q_ct.angularDistance(it->second.q_ct) / kDeg);
    }
  }
  EXPECT_GT(in_dropout, 100);
  EXPECT_EQ(flagged, in_dropout);
  EXPECT_LT(max_gap_s, 0.1);
  EXPECT_GT(compared, 50);
  EXPECT_LT(worst_q_ct_end_deg, 1.0);
  const char* what[] = {"paper, gate 0°", "paper, gate 30°", "landmark frame, gate 0°",
                        "landmark frame, gate 30°"};
  for (std::size_t i = 0; i < configs.size(); ++i) {
    std::cout << what[i] << ", heading dropout from " << kDropoutT0
              << " s (start 3): " << describe(h[i]) << "\n";
  }
  std::cout << "  estimator (landmark frame, gate 30°): " << est.size() << " estimates, " << flagged
            << "/" << in_dropout << " heading-stale, largest gap " << max_gap_s
            << " s; world yaw error " << yaw_err_at_t0 << "° at the dropout, ≤ " << yaw_err_max
            << "° during it, " << yaw_err_end << "° at the end; q_ct vs truth ≤ "
            << worst_q_ct_end_deg << "° over the last 3 s\n";
}

}  // namespace
}  // namespace pcvpc::experiments
