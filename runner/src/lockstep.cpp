#include "pcvpc/runner/lockstep.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "pcvpc/params/params.hpp"
#include "pcvpc/runner/fault_injection.hpp"
#include "pcvpc/sim/simulator.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"
#include "pcvpc/transport/wire.hpp"

namespace pcvpc::runner {

/// Publisher handed to a participant while it runs at `utime`.
class LockstepRunner::BusPublisher : public transport::Publisher {
 public:
  BusPublisher(LockstepRunner* runner, std::int64_t utime) : runner_(runner), utime_(utime) {}
  void publishRaw(const std::string& channel, const void* data, int size) override {
    runner_->publish(channel, utime_, data, size);
  }

 private:
  LockstepRunner* runner_;
  std::int64_t utime_;
};

LockstepRunner::LockstepRunner(std::unique_ptr<sim::Simulator> sim,
                               std::vector<std::unique_ptr<transport::Node>> nodes,
                               const LockstepParams& params, transport::FlightId flight_id)
    : sim_(std::move(sim)), nodes_(std::move(nodes)), params_(params), flight_id_(flight_id) {
  if (flight_id_ == transport::kNoFlight) {
    throw std::invalid_argument("LockstepRunner: the flight id must be non-zero");
  }
  now_ = sim_->nowUtime();
  inputs_.resize(nodes_.size());
  next_tick_.resize(nodes_.size());
  latency_us_.resize(nodes_.size());
  clocks_.resize(nodes_.size());
  time_bases_.resize(nodes_.size());
  for (std::size_t i = 0; i < nodes_.size(); ++i) attach(i, now_);
  measured_controller_us_ = params_.latency.controller_us;
}

void LockstepRunner::attach(std::size_t i, std::int64_t utime) {
  const transport::Node& n = *nodes_[i];
  // The process's NodeClock: the wall clock now, advancing with simulated time from here.
  advanceWallClock(utime);
  clocks_[i] = std::make_unique<transport::NodeClock>(
      [this] { return clock_utime_ + wall_offset_us_; }, [this] { return clock_utime_; });
  time_bases_[i] = transport::StartupTimeBase();
  inputs_[i] = n.inputChannels();
  next_tick_[i] = n.tickPeriodUs() > 0 ? utime + n.tickPeriodUs() : INT64_MAX;
  const std::string name = n.name();
  if (name == "controller") controller_index_ = static_cast<int>(i);
  latency_us_[i] = name == "perception"   ? params_.latency.perception_us
                   : name == "estimator"  ? params_.latency.estimator_us
                   : name == "controller" ? params_.latency.controller_us
                                          : 0;
}

void LockstepRunner::scheduleRestart(const std::string& name, std::int64_t kill_utime,
                                     std::int64_t down_us, NodeFactory factory) {
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    if (nodes_[i] != nullptr && nodes_[i]->name() == name) {
      restarts_.push_back(Restart{i, kill_utime, kill_utime + std::max<std::int64_t>(0, down_us),
                                  std::move(factory)});
      return;
    }
  }
  throw std::invalid_argument("scheduleRestart: no node named '" + name + "'");
}

LockstepRunner::Restart* LockstepRunner::nextRestart() {
  Restart* next = nullptr;
  for (Restart& r : restarts_) {
    if (r.started) continue;
    if (next == nullptr || r.nextUtime() < next->nextUtime()) next = &r;
  }
  return next;
}

void LockstepRunner::carryOut(Restart& r) {
  if (!r.killed) {
    r.killed = true;
    nodes_[r.node].reset();
    inputs_[r.node].clear();
    next_tick_[r.node] = INT64_MAX;
    // What was on its way to the dead process is lost.
    decltype(queue_) kept;
    while (!queue_.empty()) {
      if (queue_.top().target != static_cast<int>(r.node)) kept.push(queue_.top());
      queue_.pop();
    }
    queue_ = std::move(kept);
  } else {
    r.started = true;
    nodes_[r.node] = r.factory();
    attach(r.node, r.start_utime);
    ++restarts_done_;
  }
}

void LockstepRunner::scheduleFlood(std::int64_t t0_utime, std::int64_t t1_utime, double rate_hz,
                                   std::uint64_t seed, bool bad_stamps) {
  if (!(rate_hz > 0.0)) throw std::invalid_argument("scheduleFlood: rate_hz must be positive");
  floods_.push_back(Flood{t0_utime, t1_utime,
                          std::max<std::int64_t>(1, std::llround(1e6 / rate_hz)),
                          std::make_unique<MalformedMessages>(seed, flight_id_), bad_stamps});
}

LockstepRunner::Flood* LockstepRunner::nextFlood() {
  Flood* next = nullptr;
  for (Flood& f : floods_) {
    if (f.next_utime >= f.end_utime) continue;
    if (next == nullptr || f.next_utime < next->next_utime) next = &f;
  }
  return next;
}

void LockstepRunner::publishFlood(Flood& f) {
  // Published as they are: the malformed ones carry the flight id already, broken or not.
  if (f.bad_stamps) {
    static constexpr std::int64_t kStamps[] = {0, 1, -1, INT64_MAX};
    const auto& channels = MalformedMessages::channels();
    const std::string& channel = channels[f.sent % channels.size()];
    const std::int64_t stamp = kStamps[(f.sent / channels.size()) % 4];
    const auto bytes = f.messages->wellFormed(channel, stamp);
    publish(channel, f.next_utime, bytes.data(), static_cast<int>(bytes.size()), false);
  } else {
    const auto [channel, bytes] = f.messages->next(f.next_utime);
    publish(channel, f.next_utime, bytes.data(), static_cast<int>(bytes.size()), false);
  }
  ++f.sent;
  ++flood_sent_;
  f.next_utime += f.period_us;
}

void LockstepRunner::scheduleWallClockStep(std::int64_t at_utime, std::int64_t step_us) {
  wall_steps_.push_back(WallStep{at_utime, step_us});
  std::sort(wall_steps_.begin(), wall_steps_.end(),
            [](const WallStep& a, const WallStep& b) { return a.at_utime > b.at_utime; });
}

void LockstepRunner::advanceWallClock(std::int64_t t) {
  while (!wall_steps_.empty() && wall_steps_.back().at_utime <= t) {
    wall_offset_us_ += wall_steps_.back().step_us;
    wall_steps_.pop_back();
  }
  clock_utime_ = t;
}

std::int64_t LockstepRunner::nodeTime(std::size_t i, std::int64_t t) {
  advanceWallClock(t);
  return clocks_[i]->now();
}

bool LockstepRunner::ofThisFlight(const std::vector<std::uint8_t>& data, int target) {
  const std::optional<transport::FlightId> id =
      transport::peekFlightId(data.data(), static_cast<int>(data.size()));
  if (!id || *id == flight_id_) return true;  // too short to say: the receiver's decode drops it
  if (target < 0) {
    sim_->countForeign();
  } else {
    nodes_[static_cast<std::size_t>(target)]->countForeign();
  }
  return false;
}

void LockstepRunner::deliver(const Event& e) {
  const auto i = static_cast<std::size_t>(e.target);
  if (!ofThisFlight(e.data, e.target)) return;
  transport::StartupTimeBase& base = time_bases_[i];
  if (!base.settled()) {
    const int n = static_cast<int>(e.data.size());
    if (const auto stamp = transport::checkedStamp(e.channel, e.data.data(), n)) {
      if (base.observe(stamp->utime, nodeTime(i, e.utime)) ==
          transport::StartupTimeBase::Verdict::kAdopted) {
        clocks_[i]->shift(base.shiftUs());  // ticks run on simulated time: nothing to re-base
      }
      if (base.withholds(stamp->utime, nodeTime(i, e.utime))) return;
    }
  }
  handOver(e);
}

void LockstepRunner::handOver(const Event& e) {
  auto& node = *nodes_[static_cast<std::size_t>(e.target)];
  BusPublisher pub(this, e.utime);
  const auto t0 = std::chrono::steady_clock::now();
  node.receive(e.channel, e.data.data(), static_cast<int>(e.data.size()),
               nodeTime(static_cast<std::size_t>(e.target), e.utime), pub);
  if (e.target == controller_index_ && e.channel == transport::kStateEstimate) {
    measured_controller_us_ =
        std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0)
            .count();
  }
}

LockstepRunner::~LockstepRunner() = default;

std::int64_t LockstepRunner::inputLatency(int target) const {
  if (target < 0) return 0;  // the plant reacts at once; actuation lag is in the sim
  if (target == controller_index_ && params_.latency.controller_latency == "measured") {
    return measured_controller_us_;
  }
  return latency_us_[static_cast<std::size_t>(target)];
}

void LockstepRunner::publish(const std::string& channel, std::int64_t utime, const void* data,
                             int size, bool stamp) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  std::vector<std::uint8_t> bytes(p, p + size);
  if (stamp) transport::stampFlightId(bytes.data(), size, flight_id_);
  if (observer_) observer_(channel, utime, bytes.data(), size);
  p = bytes.data();
  // The sim's autopilot takes CONTROL and, for its braking failsafe, STATE_ESTIMATE.
  if (channel == transport::kControl || channel == transport::kStateEstimate) {
    queue_.push(Event{utime, seq_++, -1, channel, std::vector<std::uint8_t>(p, p + size)});
  }
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const auto& in = inputs_[i];
    if (std::find(in.begin(), in.end(), channel) == in.end()) continue;
    const int target = static_cast<int>(i);
    queue_.push(Event{utime + inputLatency(target), seq_++, target, channel,
                      std::vector<std::uint8_t>(p, p + size)});
  }
}

void LockstepRunner::injectFromBus(const std::string& channel, std::int64_t utime,
                                   const void* data, int size) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  // The sim's autopilot takes CONTROL and, for its braking failsafe, STATE_ESTIMATE.
  if (channel == transport::kControl || channel == transport::kStateEstimate) {
    queue_.push(Event{utime, seq_++, -1, channel, std::vector<std::uint8_t>(p, p + size)});
  }
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const auto& in = inputs_[i];
    if (std::find(in.begin(), in.end(), channel) == in.end()) continue;
    const int target = static_cast<int>(i);
    queue_.push(Event{utime + inputLatency(target), seq_++, target, channel,
                      std::vector<std::uint8_t>(p, p + size)});
  }
}

void LockstepRunner::processEventsUpTo(std::int64_t t) {
  // Ticks and events interleave in time order; handling one may enqueue more at or before t.
  while (true) {
    std::int64_t t_event = queue_.empty() ? INT64_MAX : queue_.top().utime;
    std::int64_t t_tick = INT64_MAX;
    std::size_t tick_node = 0;
    for (std::size_t i = 0; i < nodes_.size(); ++i) {
      if (next_tick_[i] < t_tick) {
        t_tick = next_tick_[i];
        tick_node = i;
      }
    }
    Restart* restart = nextRestart();
    const std::int64_t t_restart = restart != nullptr ? restart->nextUtime() : INT64_MAX;
    Flood* flood = nextFlood();
    const std::int64_t t_flood = flood != nullptr ? flood->next_utime : INT64_MAX;
    if (std::min({t_event, t_tick, t_restart, t_flood}) > t) return;
    if (t_restart <= std::min({t_event, t_tick, t_flood})) {
      carryOut(*restart);
      continue;
    }
    if (t_flood <= std::min(t_event, t_tick)) {
      publishFlood(*flood);
      continue;
    }
    if (t_event <= t_tick) {
      Event e = queue_.top();
      queue_.pop();
      if (e.target < 0) {
        if (ofThisFlight(e.data, -1)) {
          if (e.channel == transport::kControl) {
            sim_->receiveControl(e.data.data(), static_cast<int>(e.data.size()), e.utime);
          } else {
            sim_->receiveEstimate(e.data.data(), static_cast<int>(e.data.size()), e.utime);
          }
        }
        continue;
      }
      deliver(e);
    } else {
      auto& node = *nodes_[tick_node];
      BusPublisher pub(this, t_tick);
      node.tick(nodeTime(tick_node, t_tick), pub);
      next_tick_[tick_node] += node.tickPeriodUs();
    }
  }
}

bool LockstepRunner::step() {
  if (sim_->done()) return false;
  const std::int64_t t = now_ + params_.step_us;
  // The simulator's outputs of (now, t] are delivered at t (quantised to the step).
  BusPublisher sim_pub(this, t);
  sim_->advanceTo(t, sim_pub);
  processEventsUpTo(t);
  now_ = t;
  return !sim_->done();
}

void LockstepRunner::run(std::int64_t max_utime) {
  while (now_ < max_utime && step()) {
  }
}

}  // namespace pcvpc::runner
