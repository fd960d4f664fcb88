#pragma once
/// @file
/// Input hygiene shared by all nodes: validate the encoding before decoding (wire.hpp), reject
/// non-finite payloads, timestamps far from the receiver's clock and out-of-order ones, count
/// every drop under its reason. Nodes never crash on bad input.

#include <cstdint>
#include <exception>
#include <optional>
#include <string>

#include "pcvpc/autopilot_status_t.hpp"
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
#include "pcvpc/transport/input_counters.hpp"
#include "pcvpc/transport/wire.hpp"
#include "pcvpc/truth_t.hpp"
#include "pcvpc/velocity_t.hpp"

namespace pcvpc::transport {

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
bool allFinite(const tag_detection_t& m);  ///< also num_tags == tags.size(), every tag finite
bool allFinite(const detected_tag_t& m);
bool allFinite(const state_estimate_t& m);
bool allFinite(const control_cmd_t& m);
bool allFinite(const mpc_plan_t& m);
bool allFinite(const reference_t& m);
bool allFinite(const truth_t& m);
bool allFinite(const sim_status_t& m);
bool allFinite(const node_health_t& m);
bool allFinite(const autopilot_status_t& m);

/// True when utime is more than kMaxClockSkewUs from now_utime (saturating: any stamp is safe).
bool outsideSkew(std::int64_t utime, std::int64_t now_utime);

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
  if (now_utime && outsideSkew(m->utime, *now_utime)) {
    ++counters->dropped_clock;
    return std::nullopt;
  }
  ++counters->received;
  return m;
}

/// The first two fields of a message.
struct MessageStamp {
  std::int64_t utime;      ///< [us]
  std::int64_t flight_id;  ///< flight.hpp
};
/// utime and flight_id of a payload on a channel of channels.hpp when it passes decodeChecked
/// (wire check, decode, finite; no receiver clock) as that channel's type; nullopt otherwise and
/// for other channels. What the runners' votes (StartupTimeBase, FlightGate) count: only inputs a
/// node could accept.
std::optional<MessageStamp> checkedStamp(const std::string& channel, const void* data, int size);

/// Fills a NODE_HEALTH message from counters.
/// `handler_errors`: exceptions a process runner caught around the node's handlers; the
/// message's field adds the decoder's (c.decoder_threw).
node_health_t makeHealth(std::int64_t utime, const std::string& node, const InputCounters& c,
                         std::int64_t handler_errors = 0);

}  // namespace pcvpc::transport
