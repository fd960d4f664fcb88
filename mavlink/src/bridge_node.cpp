#include "pcvpc/mavlink/bridge_node.hpp"

#include <optional>
#include <utility>

#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"

namespace pcvpc::mavlink {
namespace {
// Datagrams (or stream reads) handled per drain: a flood cannot starve the LCM side.
constexpr int kMaxReadsPerDrain = 256;
}  // namespace

MavlinkBridgeNode::MavlinkBridgeNode(const BridgeParams& params, bool arm_requested,
                                     std::unique_ptr<Link> link)
    : link_(std::move(link)), bridge_(params, arm_requested, *link_), rx_(65536) {}

std::vector<std::string> MavlinkBridgeNode::inputChannels() const {
  return {transport::kControl, transport::kStateEstimate};
}

namespace {
/// decodeChecked, then in order on its channel: one verdict counted per input.
template <class Msg>
std::optional<Msg> decodeInOrder(const void* data, int size, std::int64_t now_utime,
                                 transport::MonotonicGate& gate, transport::InputCounters* c) {
  transport::InputCounters one;
  auto m = transport::decodeChecked<Msg>(data, size, now_utime, &one);
  if (m && !gate.accept(m->utime)) {
    one.received = 0;
    one.dropped_order = 1;
    m.reset();
  }
  *c += one;
  return m;
}
}  // namespace

void MavlinkBridgeNode::receive(const std::string& channel, const void* data, int size,
                                std::int64_t now_utime, transport::Publisher& out) {
  drainLink(now_utime, out);  // the autopilot's news first (its arming state, its clock)
  if (channel == transport::kControl) {
    if (const auto cmd =
            decodeInOrder<control_cmd_t>(data, size, now_utime, control_gate_, &counters_)) {
      bridge_.onControl(*cmd, now_utime);
    }
  } else if (channel == transport::kStateEstimate) {
    if (const auto est =
            decodeInOrder<state_estimate_t>(data, size, now_utime, estimate_gate_, &counters_)) {
      bridge_.onEstimate(*est, now_utime);
    }
  }
}

void MavlinkBridgeNode::drainLink(std::int64_t now_utime, transport::Publisher& out) {
  for (int i = 0; i < kMaxReadsPerDrain; ++i) {
    const std::size_t n = link_->receive(rx_.data(), rx_.size());
    if (n == 0) return;
    bridge_.onBytes(rx_.data(), n, link_->datagrams(), now_utime, out);
  }
}

void MavlinkBridgeNode::tick(std::int64_t now_utime, transport::Publisher& out) {
  drainLink(now_utime, out);
  bridge_.tick(now_utime, out);
}

}  // namespace pcvpc::mavlink
