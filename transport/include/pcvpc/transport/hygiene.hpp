#pragma once
/// @file
/// Input hygiene shared by all nodes: validate the encoding before decoding (wire.hpp), reject
/// non-finite payloads, timestamps far from the receiver's clock and out-of-order ones, count
/// every drop under its reason. Nodes never crash on bad input.

#include <cstdint>
#include <exception>
#include <optional>
#include <string>

#include "pcvpc/control_cmd_t.hpp"
#include "pcvpc/heading_t.hpp"
#include "pcvpc/image_t.hpp"
#include "pcvpc/imu_t.hpp"
#include "pcvpc/mpc_plan_t.hpp"
#include "pcvpc/node_health_t.hpp"
#include "pcvpc/reference_t.hpp"
#include "pcvpc/sim_status_t.hpp"
#include "pcvpc/state_estimate_t.hpp"
#include "pcvpc/tag_detection_t.hpp"
#include "pcvpc/transport/wire.hpp"
#include "pcvpc/truth_t.hpp"
#include "pcvpc/velocity_t.hpp"

namespace pcvpc::transport {

/// Counters of one node's inputs.
/// Counters of one node's inputs; each dropped message is counted under exactly one reason.
struct InputCounters {
  std::int64_t received = 0;           ///< accepted
  std::int64_t dropped_decode = 0;     ///< wrong type fingerprint, truncated, trailing bytes
  std::int64_t dropped_nonfinite = 0;  ///< NaN/Inf in a numeric field
  std::int64_t dropped_order = 0;      ///< timestamp not after the previous one on that stream
  std::int64_t dropped_invalid = 0;    ///< other validation failures (set by the node)
  std::int64_t dropped_length = 0;     ///< a length field lies (WireError::kLength)
  std::int64_t dropped_size = 0;       ///< sizes outside the type's maxima (WireError::kSize)
  std::int64_t dropped_clock = 0;      ///< utime more than kMaxClockSkewUs from the receiver
  /// Not a reason of its own: of the dropped_decode, those where lcm-gen's decoder threw after
  /// checkWire() had passed the payload — a gap in checkWire (0 unless a bug; the fuzz targets
  /// abort on it, NODE_HEALTH reports it in handler_errors).
  std::int64_t decoder_threw = 0;

  std::int64_t dropped() const {
    return dropped_decode + dropped_nonfinite + dropped_order + dropped_invalid + dropped_length +
           dropped_size + dropped_clock;
  }
  /// Adds another set of counters (a node that merges its decoder's and its logic's tallies).
  InputCounters& operator+=(const InputCounters& o);
};

/// The receiver's clock [us] against which a message's utime is judged; kNoReceiverClock for
/// readers without one (log tools, which take the recorded stream as it is).
using ReceiverClock = std::optional<std::int64_t>;
inline constexpr ReceiverClock kNoReceiverClock = std::nullopt;
/// A message whose utime is further than this from the receiver's clock is implausible: sensor
/// and compute latencies are milliseconds, a bit flip in a timestamp is usually seconds to years.
inline constexpr std::int64_t kMaxClockSkewUs = 1000000;

/// True when every floating-point field is finite (and array sizes are consistent).
bool allFinite(const imu_t& m);
bool allFinite(const velocity_t& m);
bool allFinite(const heading_t& m);
bool allFinite(const image_t& m);
bool allFinite(const tag_detection_t& m);
bool allFinite(const state_estimate_t& m);
bool allFinite(const control_cmd_t& m);
bool allFinite(const mpc_plan_t& m);
bool allFinite(const reference_t& m);
bool allFinite(const truth_t& m);
bool allFinite(const sim_status_t& m);
bool allFinite(const node_health_t& m);

/// Counts a checkWire() verdict other than kNone under its reason.
void countWireError(WireError e, InputCounters* counters);

/// The one receive path of every node, runner and log tool: checks the encoding (checkWire),
/// decodes, checks that every number is finite and, with a receiver clock, that utime is within
/// kMaxClockSkewUs of it. Returns nullopt and counts the reason when any check fails; counts
/// `received` on success. Never throws for any input bytes.
template <class Msg>
std::optional<Msg> decodeChecked(const void* data, int size, ReceiverClock now_utime,
                                 InputCounters* counters) {
  const WireError wire = checkWire<Msg>(data, size);
  if (wire != WireError::kNone) {
    countWireError(wire, counters);
    return std::nullopt;
  }
  std::optional<Msg> m(std::in_place);
  try {
    if (m->decode(data, 0, size) != size) {  // cannot happen after checkWire; kept as a guard
      ++counters->dropped_decode;
      return std::nullopt;
    }
  } catch (const std::exception&) {  // idem: lcm-gen throws on lengths checkWire has checked
    ++counters->dropped_decode;
    ++counters->decoder_threw;
    return std::nullopt;
  }
  if (!allFinite(*m)) {
    ++counters->dropped_nonfinite;
    return std::nullopt;
  }
  if (now_utime &&
      (m->utime > *now_utime + kMaxClockSkewUs || m->utime < *now_utime - kMaxClockSkewUs)) {
    ++counters->dropped_clock;
    return std::nullopt;
  }
  ++counters->received;
  return m;
}

/// Rejects timestamps that do not increase on one stream.
class MonotonicGate {
 public:
  /// True (and remembers utime) when utime is strictly after the last accepted one.
  bool accept(std::int64_t utime) {
    if (has_last_ && utime <= last_) return false;
    last_ = utime;
    has_last_ = true;
    return true;
  }
  void reset() { has_last_ = false; }

 private:
  std::int64_t last_ = 0;
  bool has_last_ = false;
};

/// Fills a NODE_HEALTH message from counters.
/// `handler_errors`: exceptions a process runner caught around the node's handlers; the
/// message's field adds the decoder's (c.decoder_threw).
node_health_t makeHealth(std::int64_t utime, const std::string& node, const InputCounters& c,
                         std::int64_t handler_errors = 0);

}  // namespace pcvpc::transport
