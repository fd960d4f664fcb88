#pragma once
/// @file
/// Image-exposure → CONTROL latency of a real-time flight log, stage by stage, and channel rates.
/// Log timestamps are receive times at the logger; TAG carries perception's own ready time.
///
/// For each detection the estimator fused (some estimate carries its image; the others are only
/// counted): the first estimate received after the detection whose image is that one or newer,
/// then the first fresh-plan CONTROL (MODE_MPC) solved from that estimate or a later one. With
/// machine stalls (pcvpc_stallprobe) a frame is marked when some CPU was unavailable for at least
/// `stall_min_ms` between its exposure and that CONTROL.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "pcvpc/tools/bench.hpp"
#include "pcvpc/tools/stall_probe.hpp"

namespace pcvpc::runner {

inline constexpr double kLatencyStallMs = 5.0;

struct ChannelTiming {
  std::int64_t messages = 0;
  double rate_hz = 0.0;
  double period_p50_ms = 0.0;
  double jitter_ms = 0.0;  ///< standard deviation of the period
  double max_gap_ms = 0.0;
};

struct LatencyAnalysis {
  std::int64_t detections = 0;             ///< TAG messages with a detection
  std::int64_t unfused_detections = 0;     ///< of those, never in an estimate (not timed)
  std::int64_t unanswered_detections = 0;  ///< fused, but the log ends before a fresh CONTROL
  // Per matched frame, from exposure [ms]:
  tools::Samples camera_ms;     ///< CAMERA at the logger
  tools::Samples tag_ready_ms;  ///< TAG ready in perception (tag_detection_t.processed_utime)
  tools::Samples tag_ms;        ///< TAG at the logger
  tools::Samples estimate_ms;   ///< fused STATE_ESTIMATE at the logger
  tools::Samples control_ms;    ///< CONTROL at the logger: the latency
  tools::Samples control_no_stall_ms;  ///< the latency of frames not marked by a stall
  std::int64_t stall_frames = 0;       ///< frames marked by a machine stall
  struct Frame {
    std::int64_t exposure_utime = 0;
    double camera_ms = 0.0;  ///< NaN when the log has no CAMERA of this exposure
    double tag_ready_ms = 0.0, tag_ms = 0.0, estimate_ms = 0.0, control_ms = 0.0;
    bool stall = false;  ///< overlapped a machine stall
  };
  std::vector<Frame> frames;  ///< the timed detections, in order
  std::map<std::string, ChannelTiming> channels;
};

/// Throws std::runtime_error when the log cannot be read.
LatencyAnalysis analyseLatency(const std::string& log_path,
                               const std::vector<tools::Stall>& stalls = {},
                               double stall_min_ms = kLatencyStallMs);

}  // namespace pcvpc::runner
