#pragma once
/// @file
/// Lockstep runner: hosts the simulator and the node objects in one process, advances simulated
/// time deterministically, models each node's compute latency by delivering its inputs late, and
/// runs as fast as the CPU allows. Same configuration and seed → identical message streams.
///
/// One flight per bus, as the process runner keeps it (transport/flight.hpp): the runner's stack
/// is one flight; everything its participants publish is stamped with the flight id, and every
/// message of another flight that reaches the bus (injectFromBus: a second stack on the same
/// URL) is dropped before any participant sees it and counted (Node::countForeign,
/// sim::Simulator::countForeign: NODE_HEALTH dropped_foreign).

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <queue>
#include <string>
#include <vector>

#include "pcvpc/transport/flight.hpp"
#include "pcvpc/transport/node.hpp"
#include "pcvpc/transport/node_clock.hpp"
#include "pcvpc/transport/publisher.hpp"

namespace pcvpc::sim {
class Simulator;
}

namespace pcvpc::runner {

class MalformedMessages;

/// Compute latency of each node, modelled as a delay between a message's publication and the
/// node handling it (a node that handles an input L later publishes its outputs L later).
struct LatencyParams {
  std::int64_t perception_us = 8000;
  std::int64_t estimator_us = 100;
  std::int64_t controller_us = 4000;
  std::string controller_latency = "fixed";

  template <class V>
  void visit(V& v) {
    v.field("perception_us", perception_us, std::int64_t{0}, std::int64_t{200000},
            "detection + PnP time (measured p50 a few ms) [us]");
    v.field("estimator_us", estimator_us, std::int64_t{0}, std::int64_t{50000},
            "estimator update [us]");
    v.field("controller_us", controller_us, std::int64_t{0}, std::int64_t{200000},
            "solve time when controller_latency is fixed [us]");
    v.choice("controller_latency", controller_latency, {"fixed", "measured"},
             "fixed: deterministic; measured: the previous solve's wall time (not reproducible)");
  }
};

struct LockstepParams {
  std::int64_t step_us = 1000;
  LatencyParams latency;

  template <class V>
  void visit(V& v) {
    v.field("step_us", step_us, std::int64_t{100}, std::int64_t{10000},
            "scheduler granularity: sim outputs are collected every step [us]");
    v.section("latency", latency,
              "Compute latency of each node, modelled as a delay between a message's publication "
              "and the node handling it.");
  }
};

/// Builds a node afresh (a respawned process: new object, empty state).
using NodeFactory = std::function<std::unique_ptr<transport::Node>()>;

/// Sees every message published by any participant, with its publication time.
using MessageObserver =
    std::function<void(const std::string& channel, std::int64_t utime, const void* data, int size)>;

class LockstepRunner {
 public:
  /// `flight_id`: the stack's flight (non-zero; throws std::invalid_argument for 0).
  LockstepRunner(std::unique_ptr<sim::Simulator> sim,
                 std::vector<std::unique_ptr<transport::Node>> nodes, const LockstepParams& params,
                 transport::FlightId flight_id = 1);
  ~LockstepRunner();

  void setObserver(MessageObserver observer) { observer_ = std::move(observer); }

  /// Runs until the simulator reports finished/failed or `max_utime` is reached.
  void run(std::int64_t max_utime);
  /// Advances by one scheduler step; false once the simulator is done.
  bool step();

  /// Kills the node named `name` at `kill_utime` — the inputs on their way to it are lost, it
  /// neither receives nor ticks — and starts `factory()` in its place `down_us` later, as a
  /// process manager respawns a crashed process. Throws std::invalid_argument for an unknown
  /// name. Restarts of one node must not overlap.
  void scheduleRestart(const std::string& name, std::int64_t kill_utime, std::int64_t down_us,
                       NodeFactory factory);
  /// Restarts carried out so far (kills, starts).
  int restartsDone() const { return restarts_done_; }

  /// Floods the bus in [t0_utime, t1_utime): every 1/rate_hz one malformed message
  /// (MalformedMessages seeded `seed`, cycling through the flight channels) is published like
  /// any participant's, so it reaches every node subscribed to its channel (with that node's
  /// input latency), the simulator (CONTROL) and the observer — a misbehaving process on the bus.
  /// The messages carry this flight's id. With `bad_stamps`, the messages are well formed instead
  /// (they pass the checked decode) but stamped 0, 1 µs, −1 or INT64_MAX in turn: what must never
  /// move a node's clock (transport::StartupTimeBase) or make it stop.
  void scheduleFlood(std::int64_t t0_utime, std::int64_t t1_utime, double rate_hz,
                     std::uint64_t seed, bool bad_stamps = false);
  /// Malformed messages published so far.
  long floodMessagesSent() const { return flood_sent_; }

  /// A message that reached the bus from outside the stack (another stack's process on the same
  /// URL), published at `utime` as it is (not stamped, not shown to the observer): it reaches
  /// every participant subscribed to `channel`, whose runner drops it unless it carries this
  /// flight's id.
  void injectFromBus(const std::string& channel, std::int64_t utime, const void* data, int size);
  transport::FlightId flightId() const { return flight_id_; }

  /// Steps the wall clock by `step_us` at `at_utime` (NTP, an operator's `date -s`). Each node
  /// runs on a transport::NodeClock, as in a process: the wall clock is read when the node starts
  /// and its time then advances with the simulated (monotonic) clock, so a step changes nothing
  /// for a running node; a node started after it takes the stepped wall time as its origin and
  /// then joins its inputs' time base (transport::StartupTimeBase's vote), as the process runner
  /// does.
  void scheduleWallClockStep(std::int64_t at_utime, std::int64_t step_us);
  /// The wall clock's offset from simulated time now [us] (the sum of the steps carried out).
  std::int64_t wallClockOffsetUs() const { return wall_offset_us_; }

  std::int64_t nowUtime() const { return now_; }
  sim::Simulator& simulator() { return *sim_; }
  const std::vector<std::unique_ptr<transport::Node>>& nodes() const { return nodes_; }

 private:
  struct Event {
    std::int64_t utime;
    std::uint64_t seq;  // FIFO among equal times: determinism
    int target;         // index into nodes_, or -1 for the simulator
    std::string channel;
    std::vector<std::uint8_t> data;
    bool operator>(const Event& o) const {
      return utime != o.utime ? utime > o.utime : seq > o.seq;
    }
  };
  class BusPublisher;

  // Enqueues a message for its subscribers; `stamp`: a participant's (carries the flight id).
  void publish(const std::string& channel, std::int64_t utime, const void* data, int size,
               bool stamp = true);
  // Whether a message may reach a participant (its flight), counting it for `target` if not.
  bool ofThisFlight(const std::vector<std::uint8_t>& data, int target);
  std::int64_t inputLatency(int target) const;
  void processEventsUpTo(std::int64_t t);
  struct Restart {
    std::size_t node;
    std::int64_t kill_utime, start_utime;
    NodeFactory factory;
    bool killed = false, started = false;
    std::int64_t nextUtime() const { return killed ? start_utime : kill_utime; }
  };
  // The earliest pending kill or start, or nullptr.
  Restart* nextRestart();
  void carryOut(Restart& r);
  void attach(std::size_t i, std::int64_t utime);  // inputs, tick and latency of nodes_[i]
  struct Flood {
    std::int64_t next_utime, end_utime, period_us;
    std::unique_ptr<MalformedMessages> messages;
    bool bad_stamps = false;
    std::size_t sent = 0;
  };
  // The flood with the earliest pending message, or nullptr.
  Flood* nextFlood();
  void publishFlood(Flood& f);
  // Carries out the wall-clock steps due at simulated time t; the clocks then read t.
  void advanceWallClock(std::int64_t t);
  // Node i's time at simulated time t.
  std::int64_t nodeTime(std::size_t i, std::int64_t t);
  // Hands event e to its node at e.utime (after its flight check and the node's StartupTimeBase).
  void deliver(const Event& e);
  void handOver(const Event& e);

  std::unique_ptr<sim::Simulator> sim_;
  std::vector<std::unique_ptr<transport::Node>> nodes_;
  std::vector<std::vector<std::string>> inputs_;
  std::vector<std::int64_t> next_tick_;
  std::vector<std::int64_t> latency_us_;  // modelled input latency of each node [us]
  int controller_index_ = -1;             // the node named "controller", -1 if none
  LockstepParams params_;
  transport::FlightId flight_id_;
  MessageObserver observer_;
  std::priority_queue<Event, std::vector<Event>, std::greater<Event>> queue_;
  std::uint64_t seq_ = 0;
  std::int64_t now_ = 0;
  std::int64_t measured_controller_us_ = 0;
  std::vector<Restart> restarts_;
  int restarts_done_ = 0;
  std::vector<Flood> floods_;
  long flood_sent_ = 0;
  struct WallStep {
    std::int64_t at_utime, step_us;
  };
  std::vector<WallStep> wall_steps_;  // pending, earliest last
  std::int64_t wall_offset_us_ = 0;   // wall clock − simulated time [us]
  // The clocks' reading while a participant runs (the event's or tick's time) [us].
  std::int64_t clock_utime_ = 0;
  std::vector<std::unique_ptr<transport::NodeClock>> clocks_;  // one per node, from its start
  std::vector<transport::StartupTimeBase> time_bases_;         // idem
};

}  // namespace pcvpc::runner
