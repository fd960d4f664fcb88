#pragma once
/// @file
/// Runs a Node on its inputs' clock (--clock message): a flight's log played into live nodes by
/// lcm-logplayer at any speed. "Now" is the newest accepted input's time, never going backwards,
/// so a log's old stamps pass the receiver check and staleness and rate limits follow the log.
///
/// Each input is handed over at its ready time — its utime, or the later time at which its
/// sender says it was produced (Node::inputReadyUtime: a detection's processed_utime, an
/// estimate's publishing time) — as a node in flight handles an input after its stamp, never
/// before; and never before the clock. The node's ticks that an input's time passes run before
/// it. A payload whose time is more than the receiver check's 1 s from the clock is handed over at
/// the clock's time, for the node to judge (and drop); what the node drops moves no clock. Before
/// the clock starts, an input stamped at or before 0 or after 2100 (StartupTimeBase::kMaxUtime) is
/// not handed over: no such stamp starts the clock. Time arithmetic saturates.
/// Nothing here reads a clock: tests drive it directly.

#include <cstdint>
#include <functional>
#include <string>

#include "pcvpc/transport/node.hpp"
#include "pcvpc/transport/publisher.hpp"

namespace pcvpc::transport {

class InputClockRunner {
 public:
  /// Runs `f` for the node's handler `what` ("receive", "tick"); the LCM runner passes its
  /// handler guard, which counts what the node throws. Default: runs f.
  using Guard = std::function<void(const char* what, const std::function<void()>& f)>;

  /// Tells the node it runs on its inputs' clock (Node::useInputClock).
  InputClockRunner(Node& node, Publisher& out, Guard guard = nullptr);

  /// One payload as it arrives from the bus.
  void arrive(const std::string& channel, const void* data, int size);
  /// Whether an input was accepted yet; before that there is no time.
  bool started() const { return started_; }
  /// The clock: the newest accepted input's time [us]; 0 before the first.
  std::int64_t now() const { return now_; }

 private:
  void handOver(const std::string& channel, const void* data, int size, std::int64_t at);
  void run(const char* what, const std::function<void()>& f);

  Node& node_;
  Publisher& out_;
  Guard guard_;
  const std::int64_t tick_period_us_;
  bool started_ = false;
  std::int64_t now_ = 0;
  std::int64_t next_tick_ = 0;
};

}  // namespace pcvpc::transport
