#include "pcvpc/perception/perception_node.hpp"

#include <utility>

#include "pcvpc/transport/channels.hpp"

namespace pcvpc::perception {

PerceptionNode::PerceptionNode(const PerceptionParams& params, Clock processed_clock)
    : perception_(params), clock_(std::move(processed_clock)) {}

std::vector<std::string> PerceptionNode::inputChannels() const { return {transport::kCamera}; }

void PerceptionNode::syncCounters() {
  counters_.received = perception_.counters().received;
  counters_.dropped_decode = decode_counters_.dropped_decode;
  counters_.dropped_nonfinite = decode_counters_.dropped_nonfinite;
  counters_.dropped_order = decode_counters_.dropped_order;
  counters_.dropped_invalid = perception_.counters().dropped_invalid;
}

void PerceptionNode::receive(const std::string& channel, const void* data, int size,
                             std::int64_t now_utime, transport::Publisher& out) {
  if (channel != transport::kCamera) return;
  const std::int64_t before = decode_counters_.dropped_nonfinite;
  std::optional<image_t> frame = transport::decodeChecked<image_t>(data, size, &decode_counters_);
  tag_detection_t msg;
  if (!frame) {
    // Answer anyway. A frame that decodes but carries NaN/Inf keeps its own time stamps.
    image_t raw;
    if (decode_counters_.dropped_nonfinite > before && raw.decode(data, 0, size) == size) {
      msg = emptyDetection(raw.utime, raw.seq, now_utime, reason::kNonFinite);
    } else {
      msg = emptyDetection(now_utime, -1, now_utime, reason::kDecodeFailed);
    }
  } else if (!gate_.accept(frame->utime)) {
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
