#include "pcvpc/runner/log_io.hpp"

#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cstdlib>
#include <iterator>
#include <map>
#include <optional>
#include <stdexcept>
#include <vector>

#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/flight.hpp"
#include "pcvpc/transport/hygiene.hpp"
#include "pcvpc/transport/wire.hpp"

namespace pcvpc::runner {
namespace {

/// The utime of a message on one of the project's flight channels (whose first field it is);
/// nothing for other channels (LCM_SELF_TEST, NODE_HEALTH stamped 0 before a node's first input).
std::optional<std::int64_t> flightUtime(const std::string& channel, const void* data, int size) {
  using namespace transport;
  static const char* const kChannels[] = {kImu,       kVelocity,      kHeading, kCamera,
                                          kTag,       kStateEstimate, kControl, kMpcPlan,
                                          kReference, kSimStatus};
  const bool flight = std::any_of(std::begin(kChannels), std::end(kChannels),
                                  [&](const char* c) { return channel == c; });
  if (!flight) return std::nullopt;
  const std::optional<std::int64_t> u = peekUtime(data, size);
  if (!u || *u <= 0) return std::nullopt;
  return u;
}

}  // namespace

LogClock detectLogClock(const std::string& path) {
  lcm::LogFile log(path, "r");
  if (!log.good()) throw std::runtime_error("cannot open LCM log " + path);
  std::vector<std::int64_t> offsets;
  while (offsets.size() < 25) {
    const lcm::LogEvent* e = log.readNextEvent();
    if (e == nullptr) break;
    if (const auto u = flightUtime(e->channel, e->data, e->datalen)) {
      offsets.push_back(std::llabs(e->timestamp - *u));
    }
  }
  if (offsets.empty()) return LogClock::kEvent;
  const auto mid = offsets.begin() + static_cast<std::ptrdiff_t>(offsets.size() / 2);
  std::nth_element(offsets.begin(), mid, offsets.end());
  return *mid > 1000000 ? LogClock::kMessage : LogClock::kEvent;
}

std::int64_t readLog(
    const std::string& path,
    const std::function<void(const std::string&, std::int64_t, const void*, int)>& fn) {
  const LogClock clock = detectLogClock(path);
  lcm::LogFile log(path, "r");
  if (!log.good()) throw std::runtime_error("cannot open LCM log " + path);
  std::int64_t n = 0;
  std::optional<std::int64_t> newest;  // kMessage: the newest flight-channel utime so far
  while (const lcm::LogEvent* e = log.readNextEvent()) {
    std::int64_t t = e->timestamp;
    if (clock == LogClock::kMessage) {
      const auto u = flightUtime(e->channel, e->data, e->datalen);
      if (u && (!newest || (*u > *newest && *u - *newest <= 1000000))) newest = u;
      if (!newest) continue;  // before the first flight message there is no time yet
      t = *newest;
    }
    fn(e->channel, t, e->data, e->datalen);
    ++n;
  }
  return n;
}

LogWriter::LogWriter(const std::string& path) : log_(std::make_unique<lcm::LogFile>(path, "w")) {
  if (!log_->good()) throw std::runtime_error("cannot write LCM log " + path);
}

LogWriter::~LogWriter() = default;

void LogWriter::write(const std::string& channel, std::int64_t utime, const void* data, int size) {
  lcm::LogEvent e;
  e.eventnum = 0;  // assigned by the writer
  e.timestamp = utime;
  e.channel = channel;
  e.datalen = size;
  e.data = const_cast<void*>(data);
  log_->writeEvent(&e);
}

std::int64_t logFlightId(const std::string& path) {
  std::map<std::int64_t, std::int64_t> votes;
  readLog(path, [&](const std::string& ch, std::int64_t, const void* d, int n) {
    if (const auto st = transport::checkedStamp(ch, d, n)) ++votes[st->flight_id];
  });
  std::int64_t id = 0, best = 0;
  for (const auto& [v, n] : votes) {
    if (n > best) id = v, best = n;
  }
  return id;
}

bool ofFlight(const void* data, int size, std::int64_t flight_id) {
  const auto id = transport::peekFlightId(data, size);
  return !id || *id == flight_id;
}

}  // namespace pcvpc::runner
