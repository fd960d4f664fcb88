#pragma once
/// @file
/// The autopilot's clock on the stack's: stack_us = autopilot_us + offset, estimated from TIMESYNC
/// round trips.
///
/// The bridge sends TIMESYNC{tc1 = 0, ts1 = t_send} (its clock, ns); the autopilot answers
/// {tc1 = its clock when it answered, ts1 = t_send} and the bridge receives it at t_recv. Whatever
/// the two delays, the autopilot's stamp lies between t_send and t_recv on the stack's clock, so
///
///     offset ∈ [t_send − tc1, t_recv − tc1] = (t_send + t_recv)/2 − tc1 ± rtt/2.
///
/// Each reply therefore bounds the offset to within half its round trip. The estimate is the
/// midpoint of the reply with the shortest round trip among those received in the last
/// `window_us` (NTP's minimum-delay filter): queueing on a serial link or a busy host only ever
/// lengthens round trips, and the shortest one is the tightest bound. Its uncertainty is that
/// reply's rtt/2, plus the drift of the two crystals over the sample's age (20 ppm: 0.2 ms over a
/// 10 s window), which is why the window is short.
///
/// A reply whose interval does not overlap the current estimate's (the autopilot rebooted, or a
/// clock was set) restarts the estimate from that reply alone (resets()). Replies with a negative
/// round trip, one longer than `max_rtt_us`, or a ts1 the bridge never sent are not used.

#include <cstdint>
#include <deque>
#include <optional>

namespace pcvpc::mavlink {

class TimeSync {
 public:
  struct Sample {
    std::int64_t recv_us;    ///< stack clock at the reply [us]
    std::int64_t offset_us;  ///< midpoint estimate [us]
    std::int64_t rtt_us;     ///< round trip [us]
  };

  TimeSync(std::int64_t window_us, std::int64_t max_rtt_us)
      : window_us_(window_us), max_rtt_us_(max_rtt_us) {}

  /// The request the bridge sends at `now_us`: its ts1 [ns] (remembered to match the reply).
  std::int64_t request(std::int64_t now_us);
  /// A reply (tc1 != 0) received at `now_us`. True when it was used.
  bool reply(std::int64_t tc1_ns, std::int64_t ts1_ns, std::int64_t now_us);

  bool valid() const { return best_.has_value(); }
  /// Current estimate [us] (0 while not valid).
  std::int64_t offsetUs() const { return best_ ? best_->offset_us : 0; }
  /// Half the round trip of the sample the estimate rests on [us] (−1 while not valid).
  std::int64_t uncertaintyUs() const { return best_ ? best_->rtt_us / 2 : -1; }
  /// The round trip of the last reply used [us] (−1 none).
  std::int64_t lastRttUs() const { return last_rtt_us_; }
  /// Autopilot time [us] → stack time [us]; nullopt while not valid.
  std::optional<std::int64_t> toStack(std::int64_t autopilot_us) const;
  std::int64_t samples() const { return samples_; }
  std::int64_t resets() const { return resets_; }
  /// Replies not used (unknown ts1, negative or too long round trip).
  std::int64_t rejected() const { return rejected_; }

 private:
  void chooseBest(std::int64_t now_us);

  std::int64_t window_us_, max_rtt_us_;
  std::deque<std::int64_t> pending_ts1_ns_;  // requests sent, oldest first (bounded)
  std::deque<Sample> window_;
  std::optional<Sample> best_;
  std::int64_t last_rtt_us_ = -1;
  std::int64_t samples_ = 0, resets_ = 0, rejected_ = 0;
};

}  // namespace pcvpc::mavlink
