// Log replay runner: replaying a lockstep flight's recorded inputs into a fresh deterministic node
// reproduces what the flight recorded (the recording is the oracle, read here independently of
// the replay's own comparison), the timing model matches the lockstep runner's, a changed config
// shows up in the comparison, and logs without the node's inputs are refused by name.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>

#include "pcvpc/runner/lockstep.hpp"
#include "pcvpc/runner/log_io.hpp"
#include "pcvpc/runner/replay.hpp"
#include "pcvpc/runner/trial.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"

namespace pcvpc::runner {
namespace {

using Payload = std::vector<std::uint8_t>;

/// The payloads on `channel`, in order.
std::vector<Payload> payloadsOn(const std::vector<LoggedMessage>& msgs,
                                const std::string& channel) {
  std::vector<Payload> out;
  for (const auto& m : msgs) {
    if (m.channel == channel) out.push_back(m.data);
  }
  return out;
}

/// Whether `replayed` holds every payload of `recorded`, in order, then at most `extra` more;
/// names the first difference.
::testing::AssertionResult startsWithTheRecording(const std::vector<Payload>& replayed,
                                                  const std::vector<Payload>& recorded,
                                                  std::size_t extra) {
  if (replayed.size() < recorded.size() || replayed.size() > recorded.size() + extra) {
    return ::testing::AssertionFailure() << replayed.size() << " replayed, " << recorded.size()
                                         << " recorded (+" << extra << " allowed)";
  }
  for (std::size_t i = 0; i < recorded.size(); ++i) {
    if (replayed[i] != recorded[i]) {
      return ::testing::AssertionFailure()
             << "message " << i << " of " << recorded.size() << " differs from the recording";
    }
  }
  return ::testing::AssertionSuccess();
}

template <class Msg>
Payload encode(const Msg& m) {
  Payload p(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(p.data(), 0, static_cast<int>(p.size()));
  return p;
}

template <class Msg>
Msg decode(const Payload& p) {
  Msg m;
  EXPECT_EQ(m.decode(p.data(), 0, static_cast<int>(p.size())), static_cast<int>(p.size()));
  return m;
}

/// A 2 s gate reach on the lockstep runner, logged; every event of the log, read back with
/// readLog and nothing of the replay.
class ReplayOfALockstepFlight : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    TrialConfig tc;
    tc.mission = loadMission("gate_reach_3");
    // Seconds-long flights: arm at the first valid feature (arming_test waits for convergence).
    tc.stack.controller.arming.max_attitude_sigma_deg = 180.0;
    tc.mission.scenario.duration_s = 2.0;
    tc.seed = 7;
    log_path_ = new std::string(::testing::TempDir() + "replay_test_" + std::to_string(::getpid()) +
                                ".lcmlog");
    tc.log_path = *log_path_;
    latency_ = tc.stack.lockstep.latency;
    runTrial(tc);
    events_ = new std::vector<LoggedMessage>();
    readLog(*log_path_, [](const std::string& ch, std::int64_t t, const void* d, int n) {
      const auto* p = static_cast<const std::uint8_t*>(d);
      events_->push_back({ch, t, Payload(p, p + n)});
    });
  }
  static void TearDownTestSuite() {
    std::filesystem::remove(*log_path_);
    delete log_path_;
    delete events_;
  }

  /// The flight's controller params that differ from the defaults, as a YAML file.
  static constexpr const char* kFlownController = "arming: {max_attitude_sigma_deg: 180}\n";

  /// Replays the flight's log into a fresh `kind` node with `config` (empty: as flown).
  static ReplayResult replay(ReplayNode kind, const std::string& config = "",
                             std::optional<std::int64_t> input_latency_us = std::nullopt) {
    std::string path = config;
    if (path.empty() && kind == ReplayNode::kController) {
      path = ::testing::TempDir() + "replay_flown_controller.yaml";
      std::ofstream(path) << kFlownController;
    }
    const auto node = makeReplayNode(kind, path);
    const NodeLog log = readNodeLog(*log_path_, *node, kind);
    return replayNode(kind, *node, log, input_latency_us);
  }

  static std::vector<Payload> recorded(const std::string& channel) {
    return payloadsOn(*events_, channel);
  }

  static std::string* log_path_;
  static std::vector<LoggedMessage>* events_;
  static LatencyParams latency_;  ///< the flight's modelled compute latencies
};
std::string* ReplayOfALockstepFlight::log_path_ = nullptr;
std::vector<LoggedMessage>* ReplayOfALockstepFlight::events_ = nullptr;
LatencyParams ReplayOfALockstepFlight::latency_;

TEST_F(ReplayOfALockstepFlight, EstimatorReplayAtTheLockstepLatencyReproducesTheRecording) {
  const ReplayResult r = replay(ReplayNode::kEstimator, "", latency_.estimator_us);
  const auto rec = recorded(transport::kStateEstimate);
  ASSERT_GT(rec.size(), 150u);  // 100 Hz over most of 2 s, plus one after each detection
  EXPECT_TRUE(startsWithTheRecording(payloadsOn(r.outputs, transport::kStateEstimate), rec, 0));
  // The replay's own comparison agrees with the recording.
  EXPECT_EQ(r.comparison.steps, static_cast<int>(rec.size()));
  EXPECT_EQ(r.comparison.matched, r.comparison.steps);
  EXPECT_EQ(r.comparison.max_diff, 0.0);
}

TEST_F(ReplayOfALockstepFlight, EstimatorReplayWithoutLatencyOnlyShiftsTheFeatureAge) {
  // By default the estimator gets its inputs at their log times, the lockstep runner's modelled
  // estimator latency earlier than in the flight: the state is the same, the feature age at
  // publication is younger by that latency.
  const ReplayResult r = replay(ReplayNode::kEstimator);
  const auto replayed = payloadsOn(r.outputs, transport::kStateEstimate);
  const auto rec = recorded(transport::kStateEstimate);
  ASSERT_EQ(replayed.size(), rec.size());
  const double latency_s = 1e-6 * static_cast<double>(latency_.estimator_us);
  int shifted = 0;
  for (std::size_t i = 0; i < rec.size(); ++i) {
    auto a = decode<state_estimate_t>(replayed[i]);
    const auto b = decode<state_estimate_t>(rec[i]);
    if (b.feature_valid) {
      // Estimates published on a tick age the feature from the tick; those published on an input
      // from the input's (earlier) arrival.
      const double shift = b.feature_age_s - a.feature_age_s;
      EXPECT_TRUE(std::abs(shift) < 1e-9 || std::abs(shift - latency_s) < 1e-9)
          << "estimate " << i << ": feature age " << a.feature_age_s << " s, recorded "
          << b.feature_age_s << " s";
      shifted += std::abs(shift) > 1e-9 ? 1 : 0;
    }
    a.feature_age_s = b.feature_age_s;
    ASSERT_TRUE(encode(a) == rec[i]) << "estimate " << i << " differs beyond its feature age";
  }
  EXPECT_GT(shifted, 0);
  EXPECT_EQ(r.comparison.matched, r.comparison.steps);
  EXPECT_EQ(r.comparison.max_diff, 0.0);
}

TEST_F(ReplayOfALockstepFlight, ControllerReplayReproducesTheRecordedCommandsAndPlans) {
  const ReplayResult r = replay(ReplayNode::kController);
  ASSERT_GT(recorded(transport::kControl).size(), 20u);  // 20 Hz playback
  // The last estimate of the flight reached the controller only after the flight ended: the
  // replay solves it, one plan, command and reference more.
  EXPECT_TRUE(startsWithTheRecording(payloadsOn(r.outputs, transport::kControl),
                                     recorded(transport::kControl), 1));
  EXPECT_TRUE(startsWithTheRecording(payloadsOn(r.outputs, transport::kReference),
                                     recorded(transport::kReference), 1));
  // Plans carry the measured solve and preparation times; everything else must match.
  const auto withoutSolveTime = [](std::vector<Payload> plans) {
    for (auto& p : plans) {
      auto m = decode<mpc_plan_t>(p);
      m.solve_ms = 0;
      m.prepare_ms = 0;
      p = encode(m);
    }
    return plans;
  };
  const auto rec_plans = withoutSolveTime(recorded(transport::kMpcPlan));
  ASSERT_GT(rec_plans.size(), 50u);
  EXPECT_TRUE(startsWithTheRecording(withoutSolveTime(payloadsOn(r.outputs, transport::kMpcPlan)),
                                     rec_plans, 1));
  EXPECT_EQ(r.comparison.steps, static_cast<int>(rec_plans.size()) + 1);
  EXPECT_EQ(r.comparison.matched, static_cast<int>(rec_plans.size()));
  EXPECT_EQ(r.comparison.max_diff, 0.0);
}

TEST_F(ReplayOfALockstepFlight, PerceptionReplayAtTheLockstepLatencyReproducesTheDetections) {
  const ReplayResult r = replay(ReplayNode::kPerception, "", latency_.perception_us);
  const auto rec = recorded(transport::kTag);
  ASSERT_GT(rec.size(), 40u);  // 30 Hz over 2 s
  int detected = 0;
  for (const auto& p : rec) detected += decode<tag_detection_t>(p).detected ? 1 : 0;
  EXPECT_GT(detected, 40);
  // The last image of the flight reached perception only after the flight ended.
  EXPECT_TRUE(startsWithTheRecording(payloadsOn(r.outputs, transport::kTag), rec, 1));
  EXPECT_EQ(r.comparison.matched, static_cast<int>(rec.size()));
  EXPECT_EQ(r.comparison.max_diff, 0.0);
}

TEST_F(ReplayOfALockstepFlight, TimingFollowsTheLockstepRunner) {
  const auto node = makeReplayNode(ReplayNode::kController, "");
  const NodeLog log = readNodeLog(*log_path_, *node, ReplayNode::kController);
  const ReplayTiming t = replayTiming(ReplayNode::kController, *node, log, std::nullopt);
  // The median estimate-to-plan delay is the lockstep runner's modelled controller latency.
  EXPECT_EQ(t.input_latency_us, latency_.controller_us);
  // Ticks keep the phase of the recorded 20 Hz playback.
  ASSERT_GT(t.period_us, 0);
  std::int64_t first_control = -1;
  for (const auto& e : *events_) {
    if (e.channel == transport::kControl) {
      first_control = e.t;
      break;
    }
  }
  ASSERT_GE(first_control, 0);
  EXPECT_EQ(((t.first_tick_utime - first_control) % t.period_us + t.period_us) % t.period_us, 0);
  EXPECT_GT(t.first_tick_utime, log.inputs.front().t);
  // An explicit latency wins; the estimator has none by default.
  EXPECT_EQ(replayTiming(ReplayNode::kController, *node, log, 12345).input_latency_us, 12345);
  const auto est = makeReplayNode(ReplayNode::kEstimator, "");
  EXPECT_EQ(replayTiming(ReplayNode::kEstimator, *est,
                         readNodeLog(*log_path_, *est, ReplayNode::kEstimator), std::nullopt)
                .input_latency_us,
            0);
}

TEST_F(ReplayOfALockstepFlight, AChangedControllerConfigShowsInTheComparison) {
  const std::string yaml = ::testing::TempDir() + "replay_no_perception.yaml";
  std::ofstream(yaml) << kFlownController << "ocp:\n  perception_objective: false\n";
  const ReplayResult r = replay(ReplayNode::kController, yaml);
  std::filesystem::remove(yaml);
  EXPECT_FALSE(payloadsOn(r.outputs, transport::kControl) == recorded(transport::kControl));
  EXPECT_GT(r.comparison.matched, 0);
  EXPECT_GT(r.comparison.max_diff, 0.0);
  for (const auto& p : payloadsOn(r.outputs, transport::kMpcPlan)) {
    ASSERT_EQ(decode<mpc_plan_t>(p).cost_perception, 0.0);
  }
}

TEST_F(ReplayOfALockstepFlight, ReportHoldsOneStepPerOutput) {
  const auto node = makeReplayNode(ReplayNode::kEstimator, "");
  const NodeLog log = readNodeLog(*log_path_, *node, ReplayNode::kEstimator);
  const ReplayResult r = replayNode(ReplayNode::kEstimator, *node, log);
  const std::string json = replayReportJson(ReplayNode::kEstimator, log, "", r);
  std::size_t steps = 0;
  for (std::size_t at = json.find("\"diff_v_mps\": 0,"); at != std::string::npos;
       at = json.find("\"diff_v_mps\": 0,", at + 1)) {
    ++steps;
  }
  EXPECT_EQ(steps, recorded(transport::kStateEstimate).size());
  EXPECT_EQ(json.rfind("{\"node\": \"estimator\", \"log\": \"" + *log_path_, 0), 0u);
  const std::string text = replaySummaryText(ReplayNode::kEstimator, log, r);
  EXPECT_NE(text.find(std::to_string(log.inputs.size()) + " inputs"), std::string::npos) << text;
}

/// The message of the std::runtime_error `fn` throws, or "" when it throws none.
template <class Fn>
std::string errorOf(Fn fn) {
  try {
    fn();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(Replay, AnEmptyLogIsAClearError) {
  const std::string path = ::testing::TempDir() + "replay_empty.lcmlog";
  std::ofstream(path).close();
  const auto node = makeReplayNode(ReplayNode::kEstimator, "");
  EXPECT_EQ(errorOf([&] { readNodeLog(path, *node, ReplayNode::kEstimator); }),
            "no estimator inputs in " + path);
  std::filesystem::remove(path);
}

TEST(Replay, ALogWithoutTheNodesInputsIsAClearError) {
  // Another system's traffic, and this stack's estimator inputs only: neither feeds a controller.
  const std::string path = ::testing::TempDir() + "replay_foreign.lcmlog";
  {
    LogWriter w(path);
    const std::uint8_t junk[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    w.write("POSE", 1000, junk, sizeof junk);
    imu_t imu{};
    imu.utime = 2000;
    const Payload p = encode(imu);
    w.write(transport::kImu, 2000, p.data(), static_cast<int>(p.size()));
  }
  const auto controller = makeReplayNode(ReplayNode::kController, "");
  EXPECT_EQ(errorOf([&] { readNodeLog(path, *controller, ReplayNode::kController); }),
            "no controller inputs in " + path);
  const auto estimator = makeReplayNode(ReplayNode::kEstimator, "");
  EXPECT_EQ(readNodeLog(path, *estimator, ReplayNode::kEstimator).inputs.size(), 1u);
  std::filesystem::remove(path);
}

TEST(Replay, AMissingLogIsAClearError) {
  const std::string path = ::testing::TempDir() + "replay_no_such.lcmlog";
  const auto node = makeReplayNode(ReplayNode::kPerception, "");
  EXPECT_EQ(errorOf([&] { readNodeLog(path, *node, ReplayNode::kPerception); }),
            "cannot open LCM log " + path);
}

TEST(Replay, NodeNamesRoundTripAndUnknownNamesAreRefused) {
  for (ReplayNode n : {ReplayNode::kController, ReplayNode::kEstimator, ReplayNode::kPerception}) {
    EXPECT_EQ(replayNodeFromName(replayNodeName(n)), n);
  }
  EXPECT_THROW(replayNodeFromName("sim"), std::invalid_argument);
}

}  // namespace
}  // namespace pcvpc::runner
