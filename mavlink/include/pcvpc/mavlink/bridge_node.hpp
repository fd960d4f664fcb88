#pragma once
/// @file
/// MavlinkBridgeNode: the bridge as a transport::Node, so the LCM process runner (flight id
/// stamping, the checked decode, NODE_HEALTH) runs it like every other node. Inputs CONTROL and
/// STATE_ESTIMATE (decodeChecked against the runner's clock, in order per channel); every tick
/// (1 ms) drains the link and runs the bridge's periodic work. Outputs IMU, VELOCITY, HEADING and
/// AUTOPILOT_STATUS (MavlinkBridge).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pcvpc/mavlink/bridge.hpp"
#include "pcvpc/mavlink/link.hpp"
#include "pcvpc/transport/node.hpp"

namespace pcvpc::mavlink {

class MavlinkBridgeNode : public transport::Node {
 public:
  /// Tick period: the longest a frame from the autopilot waits before it is published [us].
  static constexpr std::int64_t kTickUs = 1000;

  MavlinkBridgeNode(const BridgeParams& params, bool arm_requested, std::unique_ptr<Link> link);

  std::string name() const override { return "mavlink"; }
  std::vector<std::string> inputChannels() const override;
  void receive(const std::string& channel, const void* data, int size, std::int64_t now_utime,
               transport::Publisher& out) override;
  std::int64_t tickPeriodUs() const override { return kTickUs; }
  void tick(std::int64_t now_utime, transport::Publisher& out) override;
  const transport::InputCounters& counters() const override { return counters_; }

  /// Reads everything the link holds and hands it to the bridge (tick() does it first).
  void drainLink(std::int64_t now_utime, transport::Publisher& out);
  const MavlinkBridge& bridge() const { return bridge_; }
  const Link& link() const { return *link_; }

 private:
  std::unique_ptr<Link> link_;
  MavlinkBridge bridge_;
  transport::InputCounters counters_;
  transport::MonotonicGate control_gate_, estimate_gate_;
  std::vector<std::uint8_t> rx_;
};

}  // namespace pcvpc::mavlink
