#pragma once
/// @file
/// One flight per bus (DESIGN §11): every message carries the id of the flight it belongs to, the
/// runners stamp it on everything a node publishes and drop, before the node sees it, every input
/// of another flight (counted as dropped_foreign in NODE_HEALTH). A second stack on the same LCM
/// URL is then dropped and counted, never fused or flown.
///
/// Where the id comes from:
/// - `--flight-id ID` on every binary, else the environment variable PCVPC_FLIGHT_ID (the
///   launcher exports it to its process group, so a respawned node inherits it and rejoins its
///   flight). 0 means "not configured".
/// - The autopilot side announces it: a sim with no configured id draws a random non-zero one
///   (randomFlightId) and prints it.
/// - A node with no configured id joins the flight of its inputs (FlightGate, the rule below).
///   A node with a configured id never changes it: no foreign stack can capture it.
///
/// Wire layout: every pcvpc type has `int64_t utime` then `int64_t flight_id` as its first two
/// fields, so an encoding holds the 8-byte fingerprint, utime at bytes 8..15 and flight_id at
/// bytes 16..23, big-endian (tests/transport/flight_test.cpp pins it for every type).

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "pcvpc/transport/publisher.hpp"

namespace pcvpc::transport {

using FlightId = std::int64_t;
/// "No flight": not configured, not yet joined. Never adopted, never stamped by a joined node.
inline constexpr FlightId kNoFlight = 0;
/// The environment variable a node reads its flight id from when `--flight-id` is not given.
inline constexpr const char* kFlightIdEnv = "PCVPC_FLIGHT_ID";
/// Byte offset of flight_id in every pcvpc encoding (after fingerprint and utime).
inline constexpr int kFlightIdOffset = 16;

/// `flag` if non-zero, else $PCVPC_FLIGHT_ID (decimal) if set and non-empty, else kNoFlight.
/// A value that is not a decimal int64 throws std::invalid_argument naming the variable.
FlightId resolveFlightId(FlightId flag);
/// A random flight id in [1, 2^63 − 1] (std::random_device): what an unconfigured sim announces.
FlightId randomFlightId();
/// A non-zero id derived from a seed (splitmix64): one per lockstep trial, reproducible.
FlightId flightIdFromSeed(std::uint64_t seed);

/// flight_id of a pcvpc payload without decoding it; nullopt when shorter than 24 bytes.
std::optional<FlightId> peekFlightId(const void* data, int size);
/// Writes `id` into bytes 16..23 of a pcvpc payload (no-op when shorter than 24 bytes).
void stampFlightId(void* data, int size, FlightId id);

/// Stamps every payload with the flight id before passing it on: the runners wrap the publisher
/// they hand to a node (and the sim's) in one, so node logic never touches the field.
class FlightStampingPublisher : public Publisher {
 public:
  FlightStampingPublisher(Publisher& inner, FlightId id) : inner_(inner), id_(id) {}
  void setFlightId(FlightId id) { id_ = id; }
  FlightId flightId() const { return id_; }
  void publishRaw(const std::string& channel, const void* data, int size) override;

 private:
  Publisher& inner_;
  FlightId id_;
  std::vector<std::uint8_t> bytes_;
};

/// Which flight a node's inputs must belong to; the runners ask it about every input before the
/// node sees it.
///
/// Configured (id != kNoFlight): an input whose flight_id (peeked from the raw bytes) is another
/// is kForeign; everything else is kDeliver (a payload too short to hold an id goes to the node,
/// whose checked decode drops it). The id never changes.
///
/// Not configured: the gate joins the flight of its inputs by a vote. Only inputs that passed the
/// checked decode vote (the caller passes their flight_id: checkedStamp()); id 0 never votes. An
/// id wins when it has at least kVotes votes spread over at least kSpanUs of the node's clock with
/// no gap longer than kMaxGapUs between them: a stream, not a handful of stray or stale messages
/// (a stack that streams wins within about kSpanUs).
/// Until then every input is kUnjoined: neither handed to the node nor counted as dropped — a
/// node that does not yet know its flight fuses nothing, since it cannot tell two stacks on its
/// bus apart. From the win on, the gate is configured with the winner. With two stacks streaming
/// on one bus, the first to complete its votes wins: configure the id where that matters.
class FlightGate {
 public:
  static constexpr int kVotes = 10;              ///< votes an id needs
  static constexpr std::int64_t kSpanUs = 500000;  ///< node time the votes must span [us]
  static constexpr std::int64_t kMaxGapUs = 250000;  ///< a longer silence restarts a tally [us]
  static constexpr std::size_t kMaxCandidates = 16;  ///< ids tallied at once (bounded memory)

  enum class Verdict { kDeliver, kForeign, kUnjoined };

  explicit FlightGate(FlightId configured = kNoFlight) : id_(configured) {}
  /// One input. `voted_id`: its flight_id when it passed the checked decode (nullopt otherwise);
  /// `now_utime`: the node's clock [us].
  Verdict admit(const void* data, int size, std::optional<FlightId> voted_id,
                std::int64_t now_utime);
  /// The flight: configured, joined, or kNoFlight.
  FlightId id() const { return id_; }
  bool joined() const { return id_ != kNoFlight; }
  /// True once, right after the call of admit() that joined a flight.
  bool justJoined() {
    const bool j = just_joined_;
    just_joined_ = false;
    return j;
  }

 private:
  struct Tally {
    int votes = 0;
    std::int64_t first_utime = 0, last_utime = 0;
  };
  FlightId id_;
  bool just_joined_ = false;
  std::map<FlightId, Tally> tallies_;
};

}  // namespace pcvpc::transport
