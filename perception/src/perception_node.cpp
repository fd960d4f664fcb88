#include "pcvpc/perception/perception_node.hpp"

#include <utility>

#include "pcvpc/transport/channels.hpp"

namespace pcvpc::perception {

PerceptionNode::PerceptionNode(const PerceptionParams& params, Clock processed_clock)
    : perception_(params), clock_(std::move(processed_clock)) {}

std::vector<std::string> PerceptionNode::inputChannels() const { return {transport::kCamera}; }

void PerceptionNode::syncCounters() {
  // The decoder's drops, with received and invalid from the logic (it counts what it processes).
  counters_ = decode_counters_;
  counters_.received = perception_.counters().received;
  counters_.dropped_invalid += perception_.counters().dropped_invalid;
}

void PerceptionNode::receive(const std::string& channel, const void* data, int size,
                             std::int64_t now_utime, transport::Publisher& out) {
  if (channel != transport::kCamera) return;
  std::optional<image_t> frame =
      transport::decodeChecked<image_t>(data, size, now_utime, &decode_counters_);
  if (!frame) {  // not a frame: counted under its reason, dropped, not answered
    syncCounters();
    return;
  }
  tag_detection_t msg;
  if (!gate_.accept(frame->utime)) {
    ++decode_counters_.dropped_order;
    msg = emptyDetection(frame->utime, frame->seq, now_utime, reason::kOutOfOrder);
  } else {
    msg = perception_.process(*frame, now_utime);
    if (clock_) msg.processed_utime = clock_();
  }
  syncCounters();
  out.publish(transport::kTag, msg);
}

}  // namespace pcvpc::perception
