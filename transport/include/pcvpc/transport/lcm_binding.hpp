#pragma once
/// @file
/// Binds node logic to a real LCM instance: the only place (with *_main.cpp) that uses lcm::LCM.

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include "pcvpc/transport/node.hpp"
#include "pcvpc/transport/node_clock.hpp"
#include "pcvpc/transport/publisher.hpp"

namespace pcvpc::transport {

/// Publisher over a non-owning lcm::LCM.
class LcmPublisher : public Publisher {
 public:
  explicit LcmPublisher(lcm::LCM* lcm) : lcm_(lcm) {}
  void publishRaw(const std::string& channel, const void* data, int size) override {
    lcm_->publish(channel, data, static_cast<unsigned int>(size));
  }

 private:
  lcm::LCM* lcm_;
};

/// Raw-payload subscriptions: handler(data, size, recv_utime).
class LcmSubscriptions {
 public:
  using Handler = std::function<void(const void* data, int size, std::int64_t recv_utime)>;
  explicit LcmSubscriptions(lcm::LCM* lcm) : lcm_(lcm) {}
  ~LcmSubscriptions();
  void subscribe(const std::string& channel, Handler handler);

 private:
  struct Entry {
    Handler handler;
    void onMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  };
  lcm::LCM* lcm_;
  std::map<std::string, std::unique_ptr<Entry>> entries_;
  std::map<std::string, lcm::Subscription*> subs_;
};

/// Installs SIGINT/SIGTERM handlers that set a flag; returns that flag.
const volatile bool& installStopFlag();

/// Runs the calling process under SCHED_FIFO at `priority` (1..99; 0 leaves it alone). Call it
/// before creating lcm::LCM so that LCM's receive thread inherits the policy. Where real-time
/// scheduling is not permitted it prints one line naming `who` and carries on with normal
/// scheduling (returns false); a priority outside 0..99 throws std::invalid_argument.
bool setRealtimePriority(int priority, const std::string& who);

/// Runs `lcm.handleTimeout` until `stop`; calls `tick(clock.now())` every `period_us` of the
/// clock (monotonic: a wall-clock step neither stops nor bursts the ticks) and `after_handle()`
/// (if set) after every handleTimeout. A shift of the clock (NodeClock::shift) of any size
/// re-bases the timer: back, the next tick comes a period later; forward, at once, without a
/// burst. Time arithmetic saturates. Returns 0 on a clean stop, 1 on an LCM failure.
int spinLcm(lcm::LCM& lcm, const NodeClock& clock, std::int64_t period_us,
            const std::function<void(std::int64_t)>& tick, const volatile bool& stop,
            const std::function<void()>& after_handle = nullptr);

/// Where a process runner's "now" comes from.
enum class ClockMode {
  kMonotonic,  ///< the NodeClock (CLOCK_REALTIME at start, then CLOCK_MONOTONIC): flights
  kMessage,    ///< the newest accepted input's utime: lcm-logplayer replays into live nodes
};
/// "monotonic" or "message"; anything else throws std::invalid_argument naming the choices.
ClockMode parseClockMode(const std::string& name);

/// How runNodeOverLcm runs a node; the defaults are a flight's.
struct RunOptions {
  ClockMode clock = ClockMode::kMonotonic;
  /// The node's clock in kMonotonic mode (nullptr: processClock()); tests inject one. The runner
  /// shifts it once if the node starts on another time base than its inputs (StartupTimeBase).
  NodeClock* node_clock = nullptr;
  /// Stops the runner when set (nullptr: SIGINT/SIGTERM, installStopFlag()).
  const volatile bool* stop = nullptr;
  /// The node's flight (flight.hpp): its inputs of other flights are dropped and counted
  /// (Node::countForeign), its outputs stamped with it. kNoFlight: the node joins the flight of
  /// its inputs (FlightGate's vote) and receives nothing until then.
  std::int64_t flight_id = 0;
};

/// The LCM process runner of a Node: opens `lcm_url`, subscribes the node's input channels,
/// drops every payload of another flight (RunOptions::flight_id, FlightGate), hands each other
/// payload over with the runner's clock as now, calls tick() at the node's period,
/// publishes NODE_HEALTH at 1 Hz, and returns on stop (0) or an LCM failure (1).
/// With ClockMode::kMonotonic (flights), now is the node's NodeClock: payloads are handed over at
/// their receive time on it, so ages, ticks and rate limits survive wall-clock steps; a node
/// started after such a step joins its inputs' time base (StartupTimeBase's vote) and re-bases
/// its timers; no sequence of inputs makes it exit or stop ticking.
/// With ClockMode::kMessage, now is the utime of the newest input the node accepted (so a log's
/// old timestamps pass the receiver-clock check and staleness follows the log) and ticks run when
/// that clock passes them; a node whose inputs stop then never times out, so flights do not use
/// it.
int runNodeOverLcm(Node& node, const std::string& lcm_url, const RunOptions& options = {});

}  // namespace pcvpc::transport
