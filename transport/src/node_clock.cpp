#include "pcvpc/transport/node_clock.hpp"

#include "pcvpc/transport/hygiene.hpp"

#include <algorithm>
#include <cstdlib>
#include <ctime>
#include <limits>
#include <utility>

namespace pcvpc::transport {
namespace {
std::int64_t readClock(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}
}  // namespace

std::int64_t wallUtime() { return readClock(CLOCK_REALTIME); }
std::int64_t monotonicUtime() { return readClock(CLOCK_MONOTONIC); }

NodeClock::NodeClock(Source wall, Source monotonic)
    : monotonic_(std::move(monotonic)), origin_utime_(wall()), origin_mono_(monotonic_()) {}

std::int64_t NodeClock::now() const {
  return addSaturating(origin_utime_, subSaturating(monotonic_(), origin_mono_));
}

NodeClock& processClock() {
  static NodeClock clock;
  return clock;
}

void NodeClock::shift(std::int64_t us) {
  origin_utime_ = addSaturating(origin_utime_, us);
  shifted_us_ = addSaturating(shifted_us_, us);
}

bool StartupTimeBase::withholds(std::int64_t utime, std::int64_t now_utime) const {
  if (settled()) return false;
  const std::int64_t d = subSaturating(utime, now_utime);
  return (d > kAgreeUs && d <= kMaxClockSkewUs) || (d < -kAgreeUs && d >= -kMaxClockSkewUs);
}

StartupTimeBase::Verdict StartupTimeBase::observe(std::int64_t utime, std::int64_t now_utime) {
  if (settled()) return verdict_;
  if (utime <= 0 || utime > kMaxUtime) return Verdict::kUndecided;
  const std::int64_t offset = subSaturating(utime, now_utime);
  // Forget what is out of the window (the node's clock only moves forward until settled).
  const auto stale = std::find_if(votes_.begin(), votes_.end(), [&](const Vote& v) {
    return subSaturating(now_utime, v.now) <= kWindowUs;
  });
  votes_.erase(votes_.begin(), stale);
  if (votes_.size() >= kMaxVotes) votes_.erase(votes_.begin());
  votes_.push_back(Vote{offset, now_utime});
  int agreeing = 0;
  std::int64_t first_now = now_utime;
  std::int64_t freshest = offset;
  for (const Vote& v : votes_) {
    const std::int64_t d = subSaturating(v.offset, offset);
    if (d > kAgreeUs || d < -kAgreeUs) continue;
    ++agreeing;
    first_now = std::min(first_now, v.now);
    freshest = std::max(freshest, v.offset);
  }
  if (agreeing < kVotes || subSaturating(now_utime, first_now) < kSpanUs) {
    return Verdict::kUndecided;
  }
  votes_.clear();
  votes_.shrink_to_fit();
  if (freshest <= kAgreeUs && freshest >= -kAgreeUs) {
    verdict_ = Verdict::kConfirmed;
  } else {
    verdict_ = Verdict::kAdopted;
    shift_us_ = freshest;
  }
  return verdict_;
}

}  // namespace pcvpc::transport
