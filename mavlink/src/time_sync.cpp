#include "pcvpc/mavlink/time_sync.hpp"

#include <algorithm>
#include <cstdlib>
#include <limits>

#include "pcvpc/transport/saturating.hpp"

namespace pcvpc::mavlink {
namespace {
constexpr std::size_t kMaxPending = 32;         // requests remembered for matching
constexpr std::int64_t kOverlapSlackUs = 1000;  // drift and stamping slack of the overlap test [us]
}  // namespace

std::int64_t TimeSync::request(std::int64_t now_us) {
  constexpr std::int64_t kMaxUs = std::numeric_limits<std::int64_t>::max() / 1000;
  const std::int64_t ts1_ns = std::clamp<std::int64_t>(now_us, -kMaxUs, kMaxUs) * 1000;
  pending_ts1_ns_.push_back(ts1_ns);
  if (pending_ts1_ns_.size() > kMaxPending) pending_ts1_ns_.pop_front();
  return ts1_ns;
}

bool TimeSync::reply(std::int64_t tc1_ns, std::int64_t ts1_ns, std::int64_t now_us) {
  const auto it = std::find(pending_ts1_ns_.begin(), pending_ts1_ns_.end(), ts1_ns);
  if (it == pending_ts1_ns_.end() || tc1_ns <= 0) {
    ++rejected_;
    return false;
  }
  pending_ts1_ns_.erase(pending_ts1_ns_.begin(), it + 1);  // older requests are lost
  const std::int64_t send_us = ts1_ns / 1000;
  const std::int64_t rtt_us = now_us - send_us;
  if (rtt_us < 0 || rtt_us > max_rtt_us_) {
    ++rejected_;
    return false;
  }
  Sample s;
  s.recv_us = now_us;
  s.rtt_us = rtt_us;
  // Midpoint of [send, recv] minus the autopilot's stamp.
  s.offset_us = send_us + rtt_us / 2 - tc1_ns / 1000;
  last_rtt_us_ = rtt_us;
  ++samples_;
  if (best_ && std::llabs(s.offset_us - best_->offset_us) >
                   (s.rtt_us + best_->rtt_us) / 2 + kOverlapSlackUs) {
    // The bounds do not overlap: the autopilot's clock restarted or was set.
    window_.clear();
    ++resets_;
  }
  window_.push_back(s);
  chooseBest(now_us);
  return true;
}

void TimeSync::chooseBest(std::int64_t now_us) {
  while (!window_.empty() && now_us - window_.front().recv_us > window_us_) window_.pop_front();
  best_.reset();
  for (const Sample& s : window_) {
    if (!best_ || s.rtt_us < best_->rtt_us) best_ = s;  // the earliest of equal round trips
  }
}

std::optional<std::int64_t> TimeSync::toStack(std::int64_t autopilot_us) const {
  if (!best_) return std::nullopt;
  return transport::addSaturating(autopilot_us, best_->offset_us);
}

}  // namespace pcvpc::mavlink
