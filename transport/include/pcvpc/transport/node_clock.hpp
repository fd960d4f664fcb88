#pragma once
/// @file
/// The clock a node runs on in real time. Message timestamps are CLOCK_REALTIME (the contract),
/// but a node that measured ages, ticks and rate limits on CLOCK_REALTIME would stop ticking for
/// 10 s after the wall clock steps back 10 s (NTP at boot, an operator's `date -s`) and would see
/// negative ages, so that no stale input could ever trip its failsafe. A NodeClock therefore reads
/// CLOCK_REALTIME once, when the node starts, and from then on advances with CLOCK_MONOTONIC:
///
///     now = wall(t_start) + (mono(t) − mono(t_start))
///
/// Its readings are in the message time base (a node stamps its outputs with them and judges an
/// input's utime against them) and never jump. The simulator's clock is the same construction, so
/// the whole stack shares one time base however the wall clock moves during a flight. Inputs' ages
/// are measured from the NodeClock time at which they were received, never from their utime.

#include <cstdint>
#include <functional>
#include <vector>

namespace pcvpc::transport {

/// CLOCK_REALTIME [us].
std::int64_t wallUtime();
/// CLOCK_MONOTONIC [us] (arbitrary origin; only differences mean anything).
std::int64_t monotonicUtime();

class NodeClock {
 public:
  using Source = std::function<std::int64_t()>;
  /// Reads `wall` once (now) and advances with `monotonic`; both injectable for tests.
  explicit NodeClock(Source wall = wallUtime, Source monotonic = monotonicUtime);
  /// The node's time [us], message time base; never decreases.
  std::int64_t now() const;
  /// Moves the clock by `us` (StartupTimeBase: a node joining a stack on another time base).
  void shift(std::int64_t us) { origin_utime_ += us; }

 private:
  Source monotonic_;
  std::int64_t origin_utime_;  // wall clock when the node started [us]
  std::int64_t origin_mono_;   // monotonic clock then [us]
};

/// The process's NodeClock, anchored at its first use (a node's runner and its own timestamps,
/// e.g. perception's processed_utime, read the same clock; only the runner shifts it).
NodeClock& processClock();

/// How a node that starts while the stack is flying joins the stack's time base. Every process
/// anchors its NodeClock at the wall clock when it starts, so a node respawned after a wall-clock
/// step reads, say, 10 s more than the processes started before the step, and would refuse all
/// its inputs as implausible (the receiver-clock check) or, within that check's 1 s, play plans
/// at the wrong times. So until its clock is settled a runner shows each input's utime to
/// observe():
///
/// - an input stamped within kAgreeUs of the node's clock confirms it (kDeliver; from then on the
///   clock is never moved again): a fresh stack, or a respawn without a step;
/// - otherwise the input is held (kHold) until the last kInputs held ones agree with their median
///   within kAgreeUs (all but one may be needed: a corrupted stamp does not block it), and the
///   clock is shifted by the freshest agreeing offset (kAdopted; shiftUs()): the least latency
///   seen is the best estimate of the stack's "now". The held inputs are then delivered in order.
///   Held inputs beyond the window that do not agree are delivered as they are (the node's checks
///   drop them).
class StartupTimeBase {
 public:
  static constexpr std::int64_t kAgreeUs = 100000;  ///< latency a live input may show [us]
  static constexpr int kInputs = 5;                 ///< held inputs that decide a shift

  enum class Verdict { kDeliver, kHold, kAdopted };
  /// An input stamped `utime` arriving at node time `now_utime`.
  Verdict observe(std::int64_t utime, std::int64_t now_utime);
  bool settled() const { return settled_; }
  /// The shift adopted (0 unless observe() returned kAdopted) [us].
  std::int64_t shiftUs() const { return shift_us_; }
  /// With kHold: true when the oldest held input falls out of the window and is to be delivered
  /// now as it is (the node will drop it); consumed by the call.
  bool releaseOldest();

 private:
  bool settled_ = false;
  bool release_oldest_ = false;
  std::int64_t shift_us_ = 0;
  std::vector<std::int64_t> offsets_;  // utime − now of the held inputs, oldest first [us]
};

}  // namespace pcvpc::transport
