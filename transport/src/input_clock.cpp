#include "pcvpc/transport/input_clock.hpp"

#include <algorithm>
#include <optional>
#include <utility>

#include "pcvpc/transport/hygiene.hpp"
#include "pcvpc/transport/node_clock.hpp"
#include "pcvpc/transport/wire.hpp"

namespace pcvpc::transport {

InputClockRunner::InputClockRunner(Node& node, Publisher& out, Guard guard)
    : node_(node), out_(out), guard_(std::move(guard)), tick_period_us_(node.tickPeriodUs()) {
  run("clock", [&] { node_.useInputClock(); });
}

void InputClockRunner::run(const char* what, const std::function<void()>& f) {
  if (guard_) {
    guard_(what, f);
  } else {
    f();
  }
}

void InputClockRunner::arrive(const std::string& channel, const void* data, int size) {
  std::optional<std::int64_t> ready;
  run("receive", [&] { ready = node_.inputReadyUtime(channel, data, size); });
  if (!ready) ready = peekUtime(data, size);
  if (!started_) {
    // No clock runs at or before 0 or after 2100: such a stamp never starts this one.
    if (ready && *ready > 0 && *ready <= StartupTimeBase::kMaxUtime) {
      handOver(channel, data, size, *ready);
    }
    return;
  }
  const bool plausible = ready && !outsideSkew(*ready, now_);
  // Not a time this clock can take: the node judges the payload at the clock's time (drops it).
  handOver(channel, data, size, plausible ? std::max(now_, *ready) : now_);
}

void InputClockRunner::handOver(const std::string& channel, const void* data, int size,
                                std::int64_t at) {
  // The ticks this input's time passes come first: in flight they happened before it arrived.
  if (started_ && tick_period_us_ > 0) {
    while (next_tick_ <= at) {
      const std::int64_t t = next_tick_;
      run("tick", [&] { node_.tick(t, out_); });
      next_tick_ = addSaturating(next_tick_, tick_period_us_);
    }
  }
  const std::int64_t received_before = node_.counters().received;
  run("receive", [&] { node_.receive(channel, data, size, at, out_); });
  if (node_.counters().received == received_before) return;  // dropped: time does not move
  if (!started_) {
    started_ = true;
    now_ = at;
    next_tick_ = addSaturating(at, tick_period_us_);
    return;
  }
  now_ = std::max(now_, at);
}

}  // namespace pcvpc::transport
