#include "pcvpc/transport/lcm_binding.hpp"

#include <sched.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <ctime>
#include <deque>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/flight.hpp"
#include "pcvpc/transport/hygiene.hpp"
#include "pcvpc/transport/input_clock.hpp"
#include "pcvpc/transport/wire.hpp"

namespace pcvpc::transport {
namespace {
volatile bool g_stop = false;
void onSignal(int) { g_stop = true; }
}  // namespace

void LcmSubscriptions::Entry::onMessage(const lcm::ReceiveBuffer* rbuf, const std::string&) {
  handler(rbuf->data, static_cast<int>(rbuf->data_size), rbuf->recv_utime);
}

void LcmSubscriptions::subscribe(const std::string& channel, Handler handler) {
  auto entry = std::make_unique<Entry>();
  entry->handler = std::move(handler);
  // LCM treats the channel as a regex; anchor it so "TAG" does not also match "TAGS".
  subs_[channel] = lcm_->subscribe("^" + channel + "$", &Entry::onMessage, entry.get());
  entries_[channel] = std::move(entry);
}

LcmSubscriptions::~LcmSubscriptions() {
  for (auto& kv : subs_) lcm_->unsubscribe(kv.second);
}

const volatile bool& installStopFlag() {
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  return g_stop;
}

bool setRealtimePriority(int priority, const std::string& who) {
  if (priority < 0 || priority > 99) {
    throw std::invalid_argument("--rt-priority " + std::to_string(priority) + ": allowed 0..99");
  }
  if (priority == 0) return false;
  sched_param sp{};
  sp.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
    std::cerr << who << ": SCHED_FIFO " << priority << " not permitted (" << std::strerror(errno)
              << "); running with normal scheduling" << std::endl;
    return false;
  }
  std::cerr << who << ": SCHED_FIFO priority " << priority << std::endl;
  return true;
}

int spinLcm(lcm::LCM& lcm, const NodeClock& clock, std::int64_t period_us,
            const std::function<void(std::int64_t)>& tick, const volatile bool& stop,
            const std::function<void()>& after_handle) {
  period_us = std::max<std::int64_t>(1, period_us);
  std::int64_t next = clock.now();
  std::int64_t shifted = clock.shiftedUs();
  while (!stop) {
    const std::int64_t now = clock.now();
    // A shift of the clock moves the timer with it: the next tick stays a period after the last.
    if (clock.shiftedUs() != shifted) {
      next = addSaturating(next, subSaturating(clock.shiftedUs(), shifted));
      shifted = clock.shiftedUs();
    }
    if (now >= next) {
      tick(now);
      next = addSaturating(next, period_us);
      if (next <= now) next = addSaturating(now, period_us);  // fell behind: skip, do not burst
      continue;
    }
    // Never wait longer than a period, whatever the arithmetic above saturated to.
    if (subSaturating(next, now) > period_us) next = addSaturating(now, period_us);
    const std::int64_t wait_us = subSaturating(next, now);  // in (0, period_us]
    const int wait_ms = static_cast<int>(std::min<std::int64_t>((wait_us + 999) / 1000, 1000));
    // A signal interrupts select() and handleTimeout returns -1: that is a stop, not a failure.
    if (lcm.handleTimeout(wait_ms) < 0) return stop ? 0 : 1;
    if (after_handle) after_handle();
  }
  return 0;
}

namespace {

/// Runs one of the node's handlers; an exception it throws is counted and reported (at most once
/// a second), never allowed to end the process. Decoding itself cannot throw (decodeChecked);
/// this guards the node's logic (OpenCV, Eigen, the solver) against inputs nobody foresaw.
class HandlerGuard {
 public:
  explicit HandlerGuard(std::string who) : who_(std::move(who)) {}
  template <class F>
  void run(const char* what, F&& f) {
    try {
      f();
    } catch (const std::exception& e) {
      report(what, e.what());
    } catch (...) {
      report(what, "unknown exception");
    }
  }
  std::int64_t errors() const { return errors_; }

 private:
  void report(const char* what, const char* msg) {
    ++errors_;
    const std::int64_t now = monotonicUtime();
    if (has_reported_ && now - last_report_utime_ < 1000000) return;
    has_reported_ = true;
    last_report_utime_ = now;
    std::cerr << who_ << ": " << what << " threw (" << msg << "); input dropped, " << errors_
              << " so far" << std::endl;
  }

  std::string who_;
  std::int64_t errors_ = 0;
  bool has_reported_ = false;
  std::int64_t last_report_utime_ = 0;  // monotonic [us]
};

}  // namespace

ClockMode parseClockMode(const std::string& name) {
  if (name == "monotonic") return ClockMode::kMonotonic;
  if (name == "message") return ClockMode::kMessage;
  throw std::invalid_argument("--clock " + name + ": allowed monotonic, message");
}

int runNodeOverLcm(Node& node, const std::string& lcm_url, const RunOptions& options) {
  lcm::LCM lcm(lcm_url);
  if (!lcm.good()) {
    std::cerr << node.name() << ": cannot open LCM at " << lcm_url << std::endl;
    return 1;
  }
  LcmPublisher lcm_pub(&lcm);
  FlightGate gate(options.flight_id);
  // Everything the node (and this runner) publishes carries the flight id (kNoFlight until the
  // gate joins one).
  FlightStampingPublisher pub(lcm_pub, gate.id());
  LcmSubscriptions subs(&lcm);
  HandlerGuard guard(node.name());
  NodeClock& node_clock = options.node_clock ? *options.node_clock : processClock();
  const volatile bool& stop = options.stop ? *options.stop : installStopFlag();
  const bool message_clock = options.clock == ClockMode::kMessage;
  const std::int64_t tick_period = node.tickPeriodUs();
  StartupTimeBase time_base;
  // Decides whether a payload reaches the node: of its flight (FlightGate), and on the monotonic
  // clock it votes on the node's time base (StartupTimeBase) until that is settled.
  auto admit = [&](const std::string& ch, const void* data, int size) -> bool {
    std::optional<MessageStamp> stamp;
    const bool time_vote = !message_clock && !time_base.settled();
    if (!gate.joined() || time_vote) stamp = checkedStamp(ch, data, size);
    // On the message clock the node's time is its inputs': the votes span their own stamps.
    const std::int64_t now = message_clock ? (stamp ? stamp->utime : 0) : node_clock.now();
    const FlightGate::Verdict v = gate.admit(
        data, size, stamp ? std::optional<FlightId>(stamp->flight_id) : std::nullopt, now);
    if (v == FlightGate::Verdict::kForeign) {
      node.countForeign();
      return false;
    }
    if (v == FlightGate::Verdict::kUnjoined) return false;
    if (gate.justJoined()) {
      pub.setFlightId(gate.id());
      std::cerr << node.name() << ": joined flight " << gate.id() << " (the id its inputs carry)"
                << std::endl;
    }
    if (time_vote && stamp) {
      if (time_base.observe(stamp->utime, node_clock.now()) ==
          StartupTimeBase::Verdict::kAdopted) {
        node_clock.shift(time_base.shiftUs());
        std::cerr << node.name() << ": inputs are stamped " << 1e-6 * time_base.shiftUs()
                  << " s from this node's clock (it started after a wall-clock step); "
                     "adopted the stack's time base"
                  << std::endl;
      }
      if (time_base.withholds(stamp->utime, node_clock.now())) return false;
    }
    return true;
  };
  auto handOver = [&](const std::string& ch, const void* data, int size) {
    guard.run("receive", [&] { node.receive(ch, data, size, node_clock.now(), pub); });
  };
  // On the message clock the node's time and ticks come from its inputs (InputClockRunner).
  std::optional<InputClockRunner> input_clock;
  if (message_clock) {
    input_clock.emplace(node, pub, [&guard](const char* what, const std::function<void()>& f) {
      guard.run(what, f);
    });
  }
  auto deliver = [&](const std::string& ch, const void* data, int size) {
    if (!input_clock) {
      handOver(ch, data, size);
      return;
    }
    input_clock->arrive(ch, data, size);
  };
  // Latest-only channels: a payload waits in `latest` until LCM's queue is drained, so only the
  // newest one is handled. Not on the message clock: there no input is stale by its arrival.
  // Another flight's payloads are dropped before: they never displace this flight's.
  const auto latest_only = node.latestOnlyChannels();
  std::map<std::string, std::vector<std::uint8_t>> latest;
  for (const std::string& ch : node.inputChannels()) {
    const bool conflate = !message_clock && std::find(latest_only.begin(), latest_only.end(), ch) !=
                                                latest_only.end();
    subs.subscribe(ch, [&admit, &deliver, &latest, ch, conflate](const void* data, int size,
                                                                  std::int64_t) {
      if (!admit(ch, data, size)) return;
      if (conflate) {
        const auto* p = static_cast<const std::uint8_t*>(data);
        latest[ch].assign(p, p + size);
        return;
      }
      deliver(ch, data, size);
    });
  }
  auto flushLatest = [&] {
    if (latest.empty()) return;
    while (lcm.handleTimeout(0) > 0) {  // drain what is queued: keep only the newest
    }
    auto pending = std::move(latest);
    latest.clear();
    for (auto& kv : pending)
      deliver(kv.first, kv.second.data(), static_cast<int>(kv.second.size()));
  };
  const std::int64_t period = tick_period > 0 ? tick_period : 100000;
  std::int64_t next_health = node_clock.now();
  std::cerr << node.name() << ": running on " << lcm_url << ", flight "
            << (gate.joined() ? std::to_string(gate.id()) : std::string("not configured (joins its inputs')"))
            << (message_clock ? " (message clock: now is the newest accepted input's utime)" : "")
            << std::endl;
  const int rc = spinLcm(
      lcm, node_clock, period,
      [&](std::int64_t now) {
        if (tick_period > 0 && !message_clock) guard.run("tick", [&] { node.tick(now, pub); });
        // Re-based like the tick timer when the clock is shifted back.
        if (now >= next_health || subSaturating(next_health, now) > 1000000) {
          const std::int64_t stamp = input_clock ? input_clock->now() : now;
          pub.publish(kNodeHealth, node.health(stamp, guard.errors()));
          next_health = addSaturating(now, 1000000);
        }
      },
      stop, flushLatest);
  if (rc == 0) guard.run("stop", [&] { node.stop(); });
  std::cerr << node.name() << ": stopped; inputs accepted " << node.counters().received
            << ", dropped " << node.counters().dropped() << ", another flight's "
            << node.droppedForeign() << std::endl;
  return rc;
}

}  // namespace pcvpc::transport
