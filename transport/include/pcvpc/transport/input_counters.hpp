#pragma once
/// @file
/// What a node counts about its inputs, and the in-order gate of one input stream. No message
/// types here: a node's core (estimator, perception) counts its inputs without depending on the
/// LCM schema; hygiene.hpp fills them while decoding.

#include <cstdint>

namespace pcvpc::transport {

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
  std::int64_t dropped_foreign = 0;    ///< another flight's (flight.hpp: FlightGate)
  /// Not a reason of its own: of the dropped_decode, those where lcm-gen's decoder threw after
  /// checkWire() had passed the payload — a gap in checkWire (0 unless a bug; the fuzz targets
  /// abort on it, NODE_HEALTH reports it in handler_errors).
  std::int64_t decoder_threw = 0;

  std::int64_t dropped() const {
    return dropped_decode + dropped_nonfinite + dropped_order + dropped_invalid + dropped_length +
           dropped_size + dropped_clock + dropped_foreign;
  }
  /// Adds another set of counters (a node that merges its decoder's and its logic's tallies).
  InputCounters& operator+=(const InputCounters& o);
};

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

}  // namespace pcvpc::transport
