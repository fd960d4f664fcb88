#pragma once
/// @file
/// LCM log files (lcm::LogFile): read every event in file order, write events.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace lcm {
class LogFile;
}

namespace pcvpc::runner {

/// The clock of a log's event times.
enum class LogClock {
  /// The logger's receive time, on the clock that stamped the messages: a log recorded next to a
  /// flight (or written by the lockstep runner in simulated time).
  kEvent,
  /// The messages' own time: a log recorded while a flight's log was played into live nodes run
  /// with --clock message holds utimes from the flight at the logger's later times. An event's
  /// time is then the newest utime of the project's flight channels seen so far — the nodes'
  /// message clock — advancing only to stamps within 1 s ahead (as the nodes' receiver check).
  kMessage,
};

/// kMessage when the median of |event time − utime| over the first flight-channel messages (up to
/// 25) exceeds 1 s, else kEvent. Throws std::runtime_error when the file cannot be opened.
LogClock detectLogClock(const std::string& path);

/// Calls fn(channel, time_us, data, size) for every event, the time on the log's clock
/// (detectLogClock: the event time, or for a log of a replay into nodes on the message clock the
/// messages' time; events before the first flight-channel message are then skipped); returns
/// the number of events handed to fn. Throws std::runtime_error when the file cannot
/// be opened.
std::int64_t readLog(
    const std::string& path,
    const std::function<void(const std::string&, std::int64_t, const void*, int)>& fn);

/// The flight a log records (transport/flight.hpp): the flight_id most of its messages that pass
/// the checked decode carry; 0 when none does. A log recorded on a bus shared with another
/// flight holds both; the log tools keep this one's messages (ofFlight).
std::int64_t logFlightId(const std::string& path);
/// True when the payload belongs to `flight_id` (or is too short to carry an id).
bool ofFlight(const void* data, int size, std::int64_t flight_id);

class LogWriter {
 public:
  explicit LogWriter(const std::string& path);  ///< throws std::runtime_error on failure
  ~LogWriter();
  void write(const std::string& channel, std::int64_t utime, const void* data, int size);

 private:
  std::unique_ptr<lcm::LogFile> log_;
};

}  // namespace pcvpc::runner
