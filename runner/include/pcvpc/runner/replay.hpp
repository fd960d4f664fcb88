#pragma once
/// @file
/// The log replay runner (offline tuning): feeds one node's recorded inputs from a flight log, in
/// time order and as fast as possible, to a fresh node (the node sees the recorded receive times
/// as its clock), and compares what it publishes with what the flight recorded. `pcvpc_replay`
/// is its command line; tests call it directly.
///
///     const auto node = makeReplayNode(ReplayNode::kController, "controller.yaml");
///     const NodeLog log = readNodeLog("flight.lcmlog", *node, ReplayNode::kController);
///     const ReplayResult r = replayNode(ReplayNode::kController, *node, log);
///     // r.outputs: what the node published; r.comparison: per step and against the recording

#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pcvpc/transport/node.hpp"

namespace pcvpc::runner {

/// The nodes a log can be replayed into.
enum class ReplayNode { kController, kEstimator, kPerception };

/// "controller", "estimator" or "perception"; anything else throws std::invalid_argument.
ReplayNode replayNodeFromName(const std::string& name);
std::string replayNodeName(ReplayNode node);

/// One message: its channel, its time [us] (the log's event time, or when a replayed node
/// published it) and its encoded payload.
struct LoggedMessage {
  std::string channel;
  std::int64_t t = 0;
  std::vector<std::uint8_t> data;
};

/// What a replay needs from a flight log: the node's inputs in file order and its recorded
/// outputs by channel (the reference the replay is compared with).
/// A log recorded on a bus that also carried another flight holds both: the replay adopts the
/// log's flight (the id most of the node's checked inputs carry) and keeps only its messages.
struct NodeLog {
  std::string path;
  std::vector<LoggedMessage> inputs;
  std::map<std::string, std::vector<LoggedMessage>> recorded;
  std::int64_t flight_id = 0;        ///< the flight replayed; the replay stamps its outputs with it
  std::int64_t foreign_messages = 0;  ///< inputs and outputs of other flights, left out
};

/// The channels the node publishes and the replay compares: MPC_PLAN, CONTROL, REFERENCE for the
/// controller; STATE_ESTIMATE for the estimator; TAG for perception.
std::vector<std::string> outputChannels(ReplayNode node);

/// A fresh node from its params YAML (empty: built-in defaults). The controller gets
/// withModelledLatency(): the replay hands its inputs over after the modelled latency, as the
/// lockstep runner does. Throws params::ConfigError for a bad file.
std::unique_ptr<transport::Node> makeReplayNode(ReplayNode node, const std::string& config_path);

/// Reads the inputs of `node` (its inputChannels()) and the recorded outputChannels(kind) from
/// the LCM log at `path`. Throws std::runtime_error when the file cannot be opened or holds no
/// input of the node (an empty log, or one from another system).
NodeLog readNodeLog(const std::string& path, const transport::Node& node, ReplayNode kind);

/// When the replay hands inputs over and ticks the node.
struct ReplayTiming {
  std::int64_t input_latency_us = 0;  ///< added to each input's log time
  std::int64_t period_us = 0;         ///< the node's tick period; 0: never ticked
  std::int64_t first_tick_utime = 0;  ///< first tick after the first input (when period_us > 0)
};

/// The timing model of a replay: the node's tick period at the tick phase of its recorded
/// periodic output (the controller's CONTROL playback, the estimator's STATE_ESTIMATE: the
/// controller's plans depend on it), else one period after the first input; the input latency
/// given, or when nullopt the median delay in the log from a STATE_ESTIMATE to the MPC_PLAN solved
/// from it for the controller (the lockstep runner's modelled latency) and 0 for the other nodes.
ReplayTiming replayTiming(ReplayNode kind, const transport::Node& node, const NodeLog& log,
                          std::optional<std::int64_t> input_latency_us);

/// The comparison of a replay's outputs with the recorded ones. A step is one replayed plan
/// (controller), estimate (estimator) or detection (perception).
struct ReplayComparison {
  int steps = 0;    ///< replayed plans, estimates or detections
  int matched = 0;  ///< of them paired with a recorded one
  /// Largest difference to the paired recorded output; NaN when nothing matched. Controller:
  /// max |u0 - recorded u0| over the four inputs [m/s^2, rad/s]; estimator: |v_w - recorded| [m/s];
  /// perception: bearing angle [rad] between frames detected in both.
  double max_diff = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::string> steps_json;  ///< one JSON object per step, for report.json
  std::string summary;                  ///< one line, ending in a newline, for summary.txt
};

/// Judges `outputs` (what the replayed node published) step by step against `log.recorded`.
ReplayComparison compareWithRecording(ReplayNode kind, const std::vector<LoggedMessage>& outputs,
                                      const NodeLog& log, std::int64_t input_latency_us);

struct ReplayResult {
  ReplayTiming timing;
  std::vector<LoggedMessage> outputs;  ///< everything the node published, with when, in order
  double wall_s = 0.0;                 ///< wall time of feeding the node [s]
  ReplayComparison comparison;
};

/// Feeds `log.inputs` to `node` (fresh, of kind `kind`) in file order: each input at its log
/// time plus the input latency, preceded by every tick due by then; compares the outputs with
/// the recording. `input_latency_us` as in replayTiming(). Throws std::invalid_argument when
/// `log` holds no input.
ReplayResult replayNode(ReplayNode kind, transport::Node& node, const NodeLog& log,
                        std::optional<std::int64_t> input_latency_us = std::nullopt);

/// report.json: the node, log, config, counts, wall time and the steps.
std::string replayReportJson(ReplayNode kind, const NodeLog& log, const std::string& config_path,
                             const ReplayResult& result);
/// summary.txt: one line of counts and wall time, then the comparison's summary.
std::string replaySummaryText(ReplayNode kind, const NodeLog& log, const ReplayResult& result);

}  // namespace pcvpc::runner
