#pragma once
/// @file
/// The perception node: CAMERA in, TAG out for every frame, behind the transport::Node interface
/// used by the LCM process runner, the lockstep runner and log replay. It decodes, converts the
/// message to an ImageFrame view and the TagDetection back (perception_messages.hpp), and
/// otherwise leaves the work to TagPerception.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pcvpc/perception/tag_perception.hpp"
#include "pcvpc/transport/node.hpp"

namespace pcvpc::perception {

class PerceptionNode : public transport::Node {
 public:
  /// Optional clock [us] read after processing to stamp processed_utime (the LCM runner passes
  /// the process's NodeClock); without it processed_utime = the now_utime handed to receive().
  using Clock = std::function<std::int64_t()>;

  explicit PerceptionNode(const PerceptionParams& params, Clock processed_clock = nullptr);

  std::string name() const override { return "perception"; }
  std::vector<std::string> inputChannels() const override;
  /// Decodes CAMERA with decodeChecked and publishes one TAG per frame. A payload that fails
  /// (not an image_t, lying lengths, sizes beyond the maxima, NaN/Inf intrinsics, utime far from
  /// now_utime) is not a frame: it is counted under its reason and dropped without an answer. A
  /// frame whose utime is not after the previous frame's is answered with "out_of_order" (not
  /// processed). Consumers should only use messages with detected = true.
  void receive(const std::string& channel, const void* data, int size, std::int64_t now_utime,
               transport::Publisher& out) override;
  std::int64_t tickPeriodUs() const override { return 0; }
  void tick(std::int64_t, transport::Publisher&) override {}
  /// Decode / non-finite / order drops of this node plus the logic's received / invalid counts.
  const transport::InputCounters& counters() const override { return counters_; }

  /// On the inputs' clock (a log played into a live node) the process clock is hours from the
  /// frames' stamps: processed_utime becomes the now_utime handed to receive() plus the time the
  /// frame took here on the process clock (decode, detection, PnP), as in flight and whatever
  /// the playback speed; without a clock, the now_utime.
  void useInputClock() override { input_clock_ = true; }

  const TagPerception& perception() const { return perception_; }

 private:
  void syncCounters();

  TagPerception perception_;
  Clock clock_;
  bool input_clock_ = false;                  // useInputClock(): clock_ measures compute time only
  transport::InputCounters decode_counters_;  // decodeChecked's own tallies
  transport::InputCounters counters_;         // merged view
  transport::MonotonicGate gate_;
};

}  // namespace pcvpc::perception
