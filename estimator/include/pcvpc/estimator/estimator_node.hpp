#pragma once
/// @file
/// EstimatorNode: the estimator behind the uniform transport::Node face (LCM process runner,
/// lockstep runner, log replay). Subscribes IMU, VELOCITY, HEADING and TAG, decodes with
/// transport::decodeChecked, converts to the estimator's values (estimator_messages.hpp) and
/// publishes STATE_ESTIMATE from tick() at publish_rate_hz — or, with stamp_schedule, on the IMU
/// samples whose stamps cross the publish_rate_hz grid and on those that fuse a detection (the
/// tick then publishes only before initialisation and while the IMU is stale).
/// Before initialisation it publishes a message with FLAG_NOT_INITIALISED set, identity
/// quaternions and zeros elsewhere (finite, so consumers' hygiene does not drop it).

#include <optional>
#include <string>
#include <vector>

#include "pcvpc/estimator/estimator.hpp"
#include "pcvpc/state_estimate_t.hpp"
#include "pcvpc/transport/node.hpp"

namespace pcvpc::estimator {

class EstimatorNode : public transport::Node {
 public:
  explicit EstimatorNode(const EstimatorParams& params);

  std::string name() const override { return "estimator"; }
  std::vector<std::string> inputChannels() const override;
  void receive(const std::string& channel, const void* data, int size, std::int64_t now_utime,
               transport::Publisher& out) override;
  /// 1e6 / publish_rate_hz [us].
  std::int64_t tickPeriodUs() const override;
  /// Publishes makeEstimate(now_utime) on STATE_ESTIMATE.
  void tick(std::int64_t now_utime, transport::Publisher& out) override;
  /// Decode failures plus the estimator's own counters (each message counted once).
  const transport::InputCounters& counters() const override { return counters_; }

  /// On the inputs' clock: a TAG is ready at its processed_utime (when perception had it, up to
  /// 1 s after the frame), every other input at its utime.
  std::optional<std::int64_t> inputReadyUtime(const std::string& channel, const void* data,
                                              int size) const override;

  /// A clean stop: with stamp_schedule, says on stderr how many measurements arrived after the
  /// IMU sample they were due to enter on (fused on arrival; EstimatorStats::late_fusions).
  void stop() override;

  /// The message tick() publishes at now_utime [us].
  state_estimate_t makeEstimate(std::int64_t now_utime) const;

  const VelocityAttitudeFeatureEstimator& estimator() const { return estimator_; }
  VelocityAttitudeFeatureEstimator& estimator() { return estimator_; }

 private:
  void refreshCounters();

  void publishOnNewImage(std::int64_t now_utime, transport::Publisher& out);
  void publishOnStampGrid(std::int64_t now_utime, transport::Publisher& out);

  VelocityAttitudeFeatureEstimator estimator_;
  std::int64_t published_image_utime_ = 0;  ///< newest fused image already in a published estimate
  std::int64_t published_interval_ = -1;    ///< stamp_schedule: newest grid interval published
  transport::InputCounters decode_counters_;  ///< decodeChecked() drops (and its own received)
  transport::InputCounters counters_;         ///< merged view
};

}  // namespace pcvpc::estimator
