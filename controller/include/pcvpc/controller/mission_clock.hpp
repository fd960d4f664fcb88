#pragma once
/// @file
/// The mission clock: the path time of the mission's reference on the controller's clock.
///
/// It runs at rate 1 from the arming plan's start. A failsafe leaves the vehicle behind its
/// schedule and slower than it (the autopilot or the velocity hold braked), so a resumed mission
/// re-times the clock (retime()): the reference restarts where the vehicle is on the path, at the
/// vehicle's own speed along it (rate ṡ₀ = v·v_ref / |v_ref|²), and its rate rises back to 1 at
/// ṡ̈ = a_catch / v_peak, which asks at most a_catch of tangential acceleration beyond the path's
/// own. A resumed plan at rate 1 instead starts a cold solve with a velocity error of the whole
/// deficit, which the solver meets with saturated rates and the tag leaves the image.
/// The mission ends later by the time the ramp gives up; the lateness is reported by the runner.

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "pcvpc/model/trajectory.hpp"

namespace pcvpc::controller {

class MissionClock {
 public:
  bool started() const { return started_; }

  /// Path time 0 at `t0_utime`, rate 1.
  void start(std::int64_t t0_utime) {
    started_ = true;
    t0_utime_ = t0_utime;
    ramp_end_utime_ = t0_utime;
  }

  /// Path time at `utime` [s]: 0 before the start and never negative.
  double at(std::int64_t utime) const {
    if (!started_) return 0.0;
    if (utime < ramp_end_utime_) return std::max(0.0, ramp_.pathTime(tauOf(utime)));
    return std::max(0.0, 1e-6 * static_cast<double>(utime - t0_utime_));
  }

  /// The clock seen from `utime` on: how a plan starting then samples its horizon.
  model::TimeScale scaleFrom(std::int64_t utime) const {
    if (utime < ramp_end_utime_) return ramp_.from(tauOf(utime));
    return {at(utime), 1.0, 0.0};
  }

  /// Re-times the clock: path time `s` [s] at `utime`, at rate `rate0` (clamped to [0, 1]) that
  /// rises to 1 at `rate_dot` [1/s] (rate_dot ≤ 0 or rate0 ≥ 1: rate 1 from `utime`).
  void retime(std::int64_t utime, double s, double rate0, double rate_dot) {
    started_ = true;
    rate0 = std::clamp(rate0, 0.0, 1.0);
    if (rate0 >= 1.0 || rate_dot <= 0.0) {
      ramp_end_utime_ = utime;
      t0_utime_ = utime - static_cast<std::int64_t>(std::llround(1e6 * s));
      return;
    }
    ramp_ = model::TimeScale{s, rate0, rate_dot};
    ramp_start_utime_ = utime;
    const double t1 = ramp_.rampEnd();
    ramp_end_utime_ = utime + static_cast<std::int64_t>(std::llround(1e6 * t1));
    t0_utime_ = ramp_end_utime_ - static_cast<std::int64_t>(std::llround(1e6 * ramp_.pathTime(t1)));
  }

  /// Whether the clock runs slower than its schedule at `utime` (a ramp after a resume).
  bool ramping(std::int64_t utime) const { return started_ && utime < ramp_end_utime_; }

  /// The origin of the rate-1 clock the ramp joins (path time 0) [us]: what a checkpoint keeps.
  std::int64_t t0Utime() const { return t0_utime_; }

 private:
  double tauOf(std::int64_t utime) const {
    return 1e-6 * static_cast<double>(utime - ramp_start_utime_);
  }

  bool started_ = false;
  std::int64_t t0_utime_ = 0;          // from ramp_end_utime_ on: s = (utime − t0) / 1e6
  std::int64_t ramp_start_utime_ = 0;  // τ = 0 of ramp_
  std::int64_t ramp_end_utime_ = 0;    // before it: s = ramp_.pathTime(τ)
  model::TimeScale ramp_;
};

}  // namespace pcvpc::controller
