#include "pcvpc/transport/node_clock.hpp"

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

std::int64_t NodeClock::now() const { return origin_utime_ + (monotonic_() - origin_mono_); }

NodeClock& processClock() {
  static NodeClock clock;
  return clock;
}

StartupTimeBase::Verdict StartupTimeBase::observe(std::int64_t utime, std::int64_t now_utime) {
  if (settled_) return Verdict::kDeliver;
  const std::int64_t offset = utime - now_utime;
  if (std::abs(offset) <= kAgreeUs) {
    settled_ = true;
    return Verdict::kDeliver;
  }
  offsets_.push_back(offset);
  if (static_cast<int>(offsets_.size()) > kInputs) {
    offsets_.erase(offsets_.begin());
    release_oldest_ = true;
  }
  if (static_cast<int>(offsets_.size()) < kInputs) return Verdict::kHold;
  std::vector<std::int64_t> sorted = offsets_;
  std::nth_element(sorted.begin(), sorted.begin() + kInputs / 2, sorted.end());
  const std::int64_t median = sorted[kInputs / 2];
  int agreeing = 0;
  std::int64_t freshest = std::numeric_limits<std::int64_t>::min();
  for (const std::int64_t o : offsets_) {
    if (std::abs(o - median) > kAgreeUs) continue;
    ++agreeing;
    freshest = std::max(freshest, o);
  }
  if (agreeing < kInputs - 1) return Verdict::kHold;
  settled_ = true;
  shift_us_ = freshest;
  return Verdict::kAdopted;
}

bool StartupTimeBase::releaseOldest() {
  const bool r = release_oldest_;
  release_oldest_ = false;
  return r;
}

}  // namespace pcvpc::transport
