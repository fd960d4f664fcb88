#pragma once
/// @file
/// Input hygiene shared by all nodes: decode with a check, reject non-finite payloads and
/// out-of-order timestamps, count every drop. Nodes never crash on bad input.

#include <cstdint>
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
#include "pcvpc/truth_t.hpp"
#include "pcvpc/velocity_t.hpp"

namespace pcvpc::transport {

/// Counters of one node's inputs.
struct InputCounters {
  std::int64_t received = 0;           ///< accepted
  std::int64_t dropped_decode = 0;     ///< failed to decode (truncated, wrong type, random bytes)
  std::int64_t dropped_nonfinite = 0;  ///< NaN/Inf in a numeric field
  std::int64_t dropped_order = 0;      ///< timestamp not after the previous one on that stream
  std::int64_t dropped_invalid = 0;    ///< other validation failures (set by the node)

  std::int64_t dropped() const {
    return dropped_decode + dropped_nonfinite + dropped_order + dropped_invalid;
  }
};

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

/// Decodes `size` bytes as Msg. Returns nullopt (and counts) when decoding fails, the buffer has
/// trailing bytes, or a field is non-finite. Counts `received` on success.
template <class Msg>
std::optional<Msg> decodeChecked(const void* data, int size, InputCounters* counters) {
  Msg m;
  if (data == nullptr || size <= 0) {
    ++counters->dropped_decode;
    return std::nullopt;
  }
  const int used = m.decode(data, 0, size);
  if (used != size) {  // -1 on failure; a short count means the payload is not this type
    ++counters->dropped_decode;
    return std::nullopt;
  }
  if (!allFinite(m)) {
    ++counters->dropped_nonfinite;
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
node_health_t makeHealth(std::int64_t utime, const std::string& node, const InputCounters& c);

}  // namespace pcvpc::transport
