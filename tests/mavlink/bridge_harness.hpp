#pragma once
// The bridge and a FakeAutopilot wired together in memory, with made-up time: each bridge send
// is one datagram delivered to the autopilot, each autopilot frame one datagram back, both at
// once (zero delay, so TIMESYNC finds the autopilot's offset exactly).
#include <gtest/gtest.h>

#include <cstdint>
#include <functional>
#include <vector>

#include "fake_autopilot.hpp"
#include "pcvpc/control_cmd_t.hpp"
#include "pcvpc/mavlink/bridge.hpp"
#include "pcvpc/transport/hygiene.hpp"
#include "pcvpc/transport/publisher.hpp"

namespace pcvpc::mavlink::test {

/// Stack time of the harness's start [us] and the autopilot's boot offset [us].
inline constexpr std::int64_t kT0 = 1700000000000000;
inline constexpr std::int64_t kBootOffset = kT0 - 5000000;  // the autopilot booted 5 s ago

class RecordingOut : public FrameOut {
 public:
  Result send(const std::uint8_t* data, std::size_t n) override {
    datagrams.emplace_back(data, data + n);
    return Result::kSent;
  }
  std::vector<std::vector<std::uint8_t>> datagrams;
};

struct BridgeHarness {
  BridgeHarness(const BridgeParams& p, bool arm) : bridge(p, arm, out), ap(kBootOffset) {
    ap.sendBytes = [this](const FakeAutopilot::Bytes& b) { to_bridge.push_back(b); };
  }

  /// Delivers everything in flight both ways until nothing is left.
  void flush() {
    while (delivered < out.datagrams.size() || !to_bridge.empty()) {
      while (delivered < out.datagrams.size()) {
        const auto& d = out.datagrams[delivered++];
        ap.receive(d.data(), d.size(), now, true);
      }
      auto batch = std::move(to_bridge);
      to_bridge.clear();
      for (const auto& d : batch) bridge.onBytes(d.data(), d.size(), true, now, lcm);
    }
  }
  /// Advances `us` in 1 ms ticks; the autopilot heartbeats at 1 Hz from the first tick and
  /// `each_ms` runs after every tick.
  void run(std::int64_t us, const std::function<void()>& each_ms = nullptr) {
    const std::int64_t end = now + us;
    while (now < end) {
      now += 1000;
      if (heartbeats && now >= next_heartbeat) {
        ap.sendHeartbeat();
        next_heartbeat = now + 1000000;
      }
      flush();
      bridge.tick(now, lcm);
      flush();
      if (each_ms) each_ms();
    }
  }
  /// A CONTROL at now (utime now).
  void control(std::int8_t mode, double thrust, double wx = 0, double wy = 0, double wz = 0) {
    control_cmd_t c{};
    c.utime = now;
    c.thrust = thrust;
    c.omega_b[0] = wx;
    c.omega_b[1] = wy;
    c.omega_b[2] = wz;
    c.mode = mode;
    bridge.onControl(c, now);
    flush();
  }
  /// LCM records of `channel` of type Msg, through the stack's receive path (every one must pass).
  template <class Msg>
  std::vector<Msg> published(const std::string& channel) const {
    std::vector<Msg> v;
    transport::InputCounters c;
    for (const auto& r : lcm.records) {
      if (r.channel != channel) continue;
      if (auto m = transport::decodeChecked<Msg>(r.data.data(), static_cast<int>(r.data.size()),
                                                 transport::kNoReceiverClock, &c)) {
        v.push_back(*m);
      }
    }
    EXPECT_EQ(c.dropped(), 0) << channel;
    return v;
  }
  std::vector<CommandLong> commands(std::uint16_t id) const {
    std::vector<CommandLong> v;
    for (const CommandLong& c : ap.received<CommandLong>())
      if (c.command == id) v.push_back(c);
    return v;
  }

  RecordingOut out;
  MavlinkBridge bridge;
  FakeAutopilot ap;
  transport::RecordingPublisher lcm;
  std::vector<FakeAutopilot::Bytes> to_bridge;
  std::size_t delivered = 0;
  std::int64_t now = kT0;
  bool heartbeats = true;
  std::int64_t next_heartbeat = 0;
};

}  // namespace pcvpc::mavlink::test
