#include "pcvpc/perception/perception_node.hpp"

#include <utility>

#include "pcvpc/perception/perception_messages.hpp"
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
  const std::int64_t started_utime = input_clock_ && clock_ ? clock_() : 0;
  std::optional<image_t> frame =
      transport::decodeChecked<image_t>(data, size, now_utime, &decode_counters_);
  if (!frame) {  // not a frame: counted under its reason, dropped, not answered
    syncCounters();
    return;
  }
  TagDetection det;
  const std::optional<ImageFrame> view = frameOf(*frame);
  if (!gate_.accept(frame->utime)) {
    ++decode_counters_.dropped_order;
    det = emptyDetection(frame->utime, frame->seq, now_utime, TagRejection::kOutOfOrder);
  } else if (!view) {  // a message at odds with itself (decodeChecked never lets one through)
    ++decode_counters_.dropped_invalid;
    det = emptyDetection(frame->utime, frame->seq, now_utime, TagRejection::kBadSize);
  } else {
    det = perception_.process(*view, now_utime);
    if (clock_ && input_clock_) {
      det.processed_utime = now_utime + (clock_() - started_utime);  // this frame's compute time
    } else if (clock_) {
      det.processed_utime = clock_();
    }
  }
  syncCounters();
  out.publish(transport::kTag, toMessage(det));
}

}  // namespace pcvpc::perception
