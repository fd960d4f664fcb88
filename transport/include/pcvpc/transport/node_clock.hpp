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

#include "pcvpc/transport/saturating.hpp"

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
  /// The node's time [us], message time base; never decreases except by shift().
  std::int64_t now() const;
  /// Moves the clock by `us` (StartupTimeBase: a node joining a stack on another time base);
  /// saturates instead of overflowing. The one way a NodeClock goes backwards: a runner that
  /// shifts it re-bases its timers.
  void shift(std::int64_t us);
  /// The sum of all shifts so far [us] (a runner's timers follow it).
  std::int64_t shiftedUs() const { return shifted_us_; }

 private:
  Source monotonic_;
  std::int64_t origin_utime_;  // wall clock when the node started [us]
  std::int64_t origin_mono_;   // monotonic clock then [us]
  std::int64_t shifted_us_ = 0;
};

/// The process's NodeClock, anchored at its first use (a node's runner and its own timestamps,
/// e.g. perception's processed_utime, read the same clock; only the runner shifts it).
NodeClock& processClock();

/// How a node that starts while the stack is flying joins the stack's time base. Every process
/// anchors its NodeClock at the wall clock when it starts, so a node respawned after a wall-clock
/// step reads, say, 10 s more than the processes started before the step and would refuse all its
/// inputs as implausible (the receiver-clock check) or, within that check's 1 s, play plans at the
/// wrong times. So until its clock is settled a runner shows every input of its flight that passed
/// the checked decode (checkedStamp(): wire check, decode, finite) to observe(), and hands every
/// input to the node unless withholds(): an input that passed the checked decode and is stamped
/// more than kAgreeUs but at most the receiver check's 1 s from the node's clock would be handled
/// on a clock that may be about to move (plans played at the wrong times), so until the vote is
/// settled it is not handed over; any other input goes to the node, whose checks judge it.
///
/// The vote: an input stamped `utime` at node time `now` votes for the offset utime − now. A
/// utime ≤ 0 or after kMaxUtime never votes (no clock runs there; such a stamp is a forgery or a
/// bit flip). An offset wins when at least kVotes votes within the last kWindowUs agree with it
/// within kAgreeUs and arrived over at least kSpanUs of the node's clock. A consistent offset over
/// half a second is a clock advancing with the node's: stale stamps (a log, a frozen sender) drift
/// apart by the time that passes, and a handful of messages cannot win. The clock is then settled
/// for good: kConfirmed when the winning offset is within kAgreeUs of zero (a fresh stack, a
/// respawn without a step), else kAdopted and the clock is to be shifted by shiftUs(), the
/// freshest agreeing offset (the least latency seen is the best estimate of the stack's "now").
/// A runner re-bases every timer and wait on the shifted clock.
class StartupTimeBase {
 public:
  static constexpr std::int64_t kAgreeUs = 100000;   ///< latency a live input may show [us]
  static constexpr int kVotes = 10;                  ///< agreeing votes that decide
  static constexpr std::int64_t kSpanUs = 500000;    ///< node time they must span [us]
  static constexpr std::int64_t kWindowUs = 2000000; ///< votes older than this are forgotten [us]
  static constexpr std::size_t kMaxVotes = 1024;     ///< votes kept at most (bounded memory)
  /// 2100-01-01T00:00:00Z [us]: stamps after it never vote (keeps all clock arithmetic far from
  /// int64 overflow).
  static constexpr std::int64_t kMaxUtime = 4102444800LL * 1000000LL;

  enum class Verdict { kUndecided, kConfirmed, kAdopted };
  /// A checked input of the node's flight stamped `utime`, arriving at node time `now_utime`.
  /// After the clock settled, returns what settled it without looking at the input.
  Verdict observe(std::int64_t utime, std::int64_t now_utime);
  bool settled() const { return verdict_ != Verdict::kUndecided; }
  /// The shift adopted (0 unless kAdopted) [us].
  std::int64_t shiftUs() const { return shift_us_; }
  /// Whether a runner holds back a checked input stamped `utime` at node time `now_utime` (see
  /// above); false once settled.
  bool withholds(std::int64_t utime, std::int64_t now_utime) const;

 private:
  struct Vote {
    std::int64_t offset, now;
  };
  Verdict verdict_ = Verdict::kUndecided;
  std::int64_t shift_us_ = 0;
  std::vector<Vote> votes_;  // oldest first
};


}  // namespace pcvpc::transport
