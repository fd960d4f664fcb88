#include "pcvpc/estimator/estimator_node.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>

#include "pcvpc/estimator/estimator_messages.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"

namespace pcvpc::estimator {

EstimatorNode::EstimatorNode(const EstimatorParams& params) : estimator_(params) {}

std::vector<std::string> EstimatorNode::inputChannels() const {
  return {transport::kImu, transport::kVelocity, transport::kHeading, transport::kTag};
}

void EstimatorNode::receive(const std::string& channel, const void* data, int size,
                            std::int64_t now_utime, transport::Publisher& out) {
  if (channel == transport::kImu) {
    if (auto m = transport::decodeChecked<imu_t>(data, size, now_utime, &decode_counters_)) {
      const bool accepted = estimator_.onImu(fromMessage(*m), now_utime);
      if (accepted && estimator_.params().stamp_schedule) publishOnStampGrid(now_utime, out);
    }
  } else if (channel == transport::kVelocity) {
    if (auto m = transport::decodeChecked<velocity_t>(data, size, now_utime, &decode_counters_)) {
      estimator_.onVelocity(fromMessage(*m), now_utime);
    }
  } else if (channel == transport::kHeading) {
    if (auto m = transport::decodeChecked<heading_t>(data, size, now_utime, &decode_counters_)) {
      estimator_.onHeading(fromMessage(*m), now_utime);
    }
  } else if (channel == transport::kTag) {
    if (auto m =
            transport::decodeChecked<tag_detection_t>(data, size, now_utime, &decode_counters_)) {
      estimator_.onTag(fromMessage(*m), now_utime);
    }
  } else {
    ++decode_counters_.dropped_invalid;  // not one of our channels
  }
  publishOnNewImage(now_utime, out);
  refreshCounters();
}

std::optional<std::int64_t> EstimatorNode::inputReadyUtime(const std::string& channel,
                                                           const void* data, int size) const {
  if (channel != transport::kTag) return std::nullopt;
  transport::InputCounters scratch;  // the real decode in receive() counts what is wrong
  const auto m =
      transport::decodeChecked<tag_detection_t>(data, size, transport::kNoReceiverClock, &scratch);
  if (!m || m->processed_utime < m->utime || m->processed_utime - m->utime > 1000000) {
    return std::nullopt;
  }
  return m->processed_utime;
}

void EstimatorNode::publishOnNewImage(std::int64_t now_utime, transport::Publisher& out) {
  // A newly fused detection goes out at once (low image → command latency), besides the fixed
  // rate: on its TAG, or on the IMU sample it waited for when it was newer than the IMU.
  if (!estimator_.params().publish_on_tag) return;
  const FilterState* s = estimator_.state();
  if (s == nullptr || s->last_fused_image_utime <= published_image_utime_) return;
  const auto e = estimator_.estimate(now_utime);
  if (!e || !e->feature_valid) return;
  out.publish(transport::kStateEstimate, toMessage(*e));
  published_image_utime_ = e->image_utime;
}

void EstimatorNode::publishOnStampGrid(std::int64_t now_utime, transport::Publisher& out) {
  // stamp_schedule: the estimate of every IMU sample that enters a new publish_rate_hz interval
  // of stamps (floor(utime / period) grew), and of every sample on which a held-back detection
  // was fused; one message when both. Which samples those are depends only on their stamps.
  const FilterState* s = estimator_.state();
  if (s == nullptr) return;
  const std::int64_t interval = s->utime / tickPeriodUs();
  const bool on_grid = interval > published_interval_;
  const bool new_image =
      estimator_.params().publish_on_tag && s->last_fused_image_utime > published_image_utime_;
  if (!on_grid && !new_image) return;
  const auto e = estimator_.estimate(now_utime);
  if (!e || (!on_grid && !e->feature_valid)) return;
  out.publish(transport::kStateEstimate, toMessage(*e));
  published_interval_ = std::max(published_interval_, interval);
  if (e->feature_valid) published_image_utime_ = std::max(published_image_utime_, e->image_utime);
}

void EstimatorNode::stop() {
  if (!estimator_.params().stamp_schedule) return;
  const EstimatorStats& st = estimator_.stats();
  std::cerr << "estimator: stamp schedule: " << st.late_fusions
            << " measurements arrived after their entry IMU sample (fused on arrival), "
            << st.tag_fused + st.tag_gated + st.feature_initialisations << " detections used"
            << std::endl;
}

void EstimatorNode::refreshCounters() {
  // What the decoder dropped, plus the filter's own tallies (it counts what it accepts).
  transport::InputCounters c = decode_counters_;
  c.received = 0;
  c += estimator_.counters();
  counters_ = c;
}

std::int64_t EstimatorNode::tickPeriodUs() const {
  return static_cast<std::int64_t>(std::llround(1e6 / estimator_.params().publish_rate_hz));
}

state_estimate_t EstimatorNode::makeEstimate(std::int64_t now_utime) const {
  if (auto e = estimator_.estimate(now_utime)) return toMessage(*e);
  state_estimate_t e{};
  e.utime = now_utime;
  e.q_wb[0] = 1.0;
  e.q_cl[0] = 1.0;
  e.feature_valid = false;
  e.feature_age_s = 0.0;
  e.sigma_bearing = M_PI;
  e.sigma_distance = 1e6;
  for (int i = 0; i < 3; ++i) {
    e.sigma_v_w[i] = 1e6;
    e.sigma_att[i] = M_PI;
  }
  e.flags = toMessageFlags(estimator_.flags(now_utime));
  return e;
}

void EstimatorNode::tick(std::int64_t now_utime, transport::Publisher& out) {
  // stamp_schedule: estimates go out on IMU samples (publishOnStampGrid); the tick speaks only
  // when those cannot: before initialisation and while the IMU is stale (the controller must
  // learn it, whatever else stopped).
  if (estimator_.params().stamp_schedule && estimator_.initialised() &&
      !estimator_.flags(now_utime).has(EstimateFlag::kImuStale)) {
    return;
  }
  const state_estimate_t e = makeEstimate(now_utime);
  out.publish(transport::kStateEstimate, e);
  if (e.feature_valid) published_image_utime_ = std::max(published_image_utime_, e.image_utime);
}

}  // namespace pcvpc::estimator
