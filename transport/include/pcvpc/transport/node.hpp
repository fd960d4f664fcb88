#pragma once
/// @file
/// The uniform face of every node's logic, used by the three runners (LCM process, lockstep,
/// log replay): raw payloads in, encoded messages out through an injected Publisher, time from the
/// caller. Implementations decode with decodeChecked() and count what they drop.
///
/// Latency model: a node handles a message at the `now_utime` it is given — the message's arrival
/// time, from which the node measures its age. The lockstep runner models a node's compute latency
/// by delivering its inputs later; the LCM runner passes the node's NodeClock (node_clock.hpp:
/// monotonic, so a wall-clock step changes no age, tick or rate limit).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "pcvpc/transport/hygiene.hpp"
#include "pcvpc/transport/publisher.hpp"

namespace pcvpc::transport {

class Node {
 public:
  virtual ~Node() = default;
  /// Short name ("perception", "estimator", "controller", "sim").
  virtual std::string name() const = 0;
  /// Channels this node subscribes to.
  virtual std::vector<std::string> inputChannels() const = 0;
  /// Handles one payload from `channel` at time now_utime [us]; may publish immediately.
  virtual void receive(const std::string& channel, const void* data, int size,
                       std::int64_t now_utime, Publisher& out) = 0;
  /// Periodic work (e.g. 100 Hz estimate, 20 Hz command playback); 0 means no periodic work.
  virtual std::int64_t tickPeriodUs() const = 0;
  virtual void tick(std::int64_t now_utime, Publisher& out) = 0;
  /// Input hygiene counters.
  virtual const InputCounters& counters() const = 0;
  /// NODE_HEALTH at utime: the input counters (makeHealth) and, for nodes with a failsafe, its
  /// entries, exits and cause. `handler_errors`: exceptions the process runner caught.
  /// Every implementation reports droppedForeign() in dropped_foreign.
  virtual node_health_t health(std::int64_t utime, std::int64_t handler_errors) const {
    node_health_t h = makeHealth(utime, name(), counters(), handler_errors);
    h.dropped_foreign += droppedForeign();
    return h;
  }
  /// Counts an input its runner dropped before handing it over: another flight's (flight.hpp).
  /// The runners count here, since the node never sees such an input.
  void countForeign() { ++dropped_foreign_; }
  std::int64_t droppedForeign() const { return dropped_foreign_; }
  /// Called by a process runner when it stops cleanly (SIGINT/SIGTERM), never after a crash or,
  /// in the lockstep runner, a kill: the place to drop state kept for a respawn.
  virtual void stop() {}
  /// Channels of which a real-time runner may hand over only the newest pending message (a
  /// controller that solves on each estimate must not work through a backlog of stale ones).
  virtual std::vector<std::string> latestOnlyChannels() const { return {}; }
  /// Called once, before the first input, by a process runner whose "now" is its inputs' time
  /// (--clock message: a log played into live nodes at any speed). The node's own compute time is
  /// then not on that clock — it would scale with the playback speed — so a node that plans with
  /// it stops doing so here.
  virtual void useInputClock() {}
  /// On the inputs' clock: when this input was ready at its sender [us] — the message's utime
  /// (nullopt) unless it says it was produced later, as a detection says with its
  /// processed_utime. The runner hands the input over at this time (never before its clock), so
  /// that the chain of live nodes is timed by each node's own compute time, as in flight.
  virtual std::optional<std::int64_t> inputReadyUtime(const std::string& /*channel*/,
                                                      const void* /*data*/, int /*size*/) const {
    return std::nullopt;
  }

 private:
  std::int64_t dropped_foreign_ = 0;
};

}  // namespace pcvpc::transport
