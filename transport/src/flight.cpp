#include "pcvpc/transport/flight.hpp"

#include <cerrno>
#include <cstdlib>
#include <limits>
#include <random>
#include <stdexcept>

#include "pcvpc/transport/node_clock.hpp"

namespace pcvpc::transport {

FlightId resolveFlightId(FlightId flag) {
  if (flag != kNoFlight) return flag;
  const char* env = std::getenv(kFlightIdEnv);
  if (env == nullptr || env[0] == '\0') return kNoFlight;
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(env, &end, 10);
  if (errno != 0 || end == env || *end != '\0') {
    throw std::invalid_argument(std::string(kFlightIdEnv) + "='" + env +
                                "': allowed a decimal int64 (0: none)");
  }
  return static_cast<FlightId>(v);
}

FlightId randomFlightId() {
  std::random_device rd;
  std::uint64_t v = 0;
  while (v == 0) {
    v = (static_cast<std::uint64_t>(rd()) << 32) ^ static_cast<std::uint64_t>(rd());
    v &= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  }
  return static_cast<FlightId>(v);
}

FlightId flightIdFromSeed(std::uint64_t seed) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL;  // splitmix64
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  z &= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  return z == 0 ? 1 : static_cast<FlightId>(z);
}

std::optional<FlightId> peekFlightId(const void* data, int size) {
  if (data == nullptr || size < kFlightIdOffset + 8) return std::nullopt;
  const auto* b = static_cast<const std::uint8_t*>(data) + kFlightIdOffset;
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | b[i];  // LCM encodes big-endian
  return static_cast<FlightId>(v);
}

void stampFlightId(void* data, int size, FlightId id) {
  if (data == nullptr || size < kFlightIdOffset + 8) return;
  auto* b = static_cast<std::uint8_t*>(data) + kFlightIdOffset;
  auto v = static_cast<std::uint64_t>(id);
  for (int i = 7; i >= 0; --i) {
    b[i] = static_cast<std::uint8_t>(v & 0xFF);
    v >>= 8;
  }
}

void FlightStampingPublisher::publishRaw(const std::string& channel, const void* data, int size) {
  if (data == nullptr || size < kFlightIdOffset + 8) {
    inner_.publishRaw(channel, data, size);
    return;
  }
  const auto* p = static_cast<const std::uint8_t*>(data);
  bytes_.assign(p, p + size);
  stampFlightId(bytes_.data(), size, id_);
  inner_.publishRaw(channel, bytes_.data(), size);
}

FlightGate::Verdict FlightGate::admit(const void* data, int size, std::optional<FlightId> voted_id,
                                      std::int64_t now_utime) {
  if (id_ != kNoFlight) {
    const std::optional<FlightId> id = peekFlightId(data, size);
    return id && *id != id_ ? Verdict::kForeign : Verdict::kDeliver;
  }
  if (!voted_id || *voted_id == kNoFlight) return Verdict::kUnjoined;
  auto it = tallies_.find(*voted_id);
  if (it == tallies_.end()) {
    if (tallies_.size() >= kMaxCandidates) {  // forget the candidate heard from least recently
      auto oldest = tallies_.begin();
      for (auto t = tallies_.begin(); t != tallies_.end(); ++t) {
        if (t->second.last_utime < oldest->second.last_utime) oldest = t;
      }
      tallies_.erase(oldest);
    }
    it = tallies_.emplace(*voted_id, Tally{0, now_utime, now_utime}).first;
  }
  Tally& t = it->second;
  const std::int64_t gap = subSaturating(now_utime, t.last_utime);
  if (gap > kMaxGapUs || gap < 0) t = Tally{0, now_utime, now_utime};  // a new stream
  ++t.votes;
  t.last_utime = now_utime;
  if (t.votes < kVotes || subSaturating(now_utime, t.first_utime) < kSpanUs) return Verdict::kUnjoined;
  id_ = *voted_id;
  just_joined_ = true;
  tallies_.clear();
  return Verdict::kDeliver;
}

}  // namespace pcvpc::transport
