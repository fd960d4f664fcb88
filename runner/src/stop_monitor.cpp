#include "pcvpc/runner/stop_monitor.hpp"

#include <algorithm>
#include <cmath>

#include "pcvpc/control_cmd_t.hpp"
#include "pcvpc/reference_t.hpp"
#include "pcvpc/sim/truth_channel.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"
#include "pcvpc/truth_t.hpp"

namespace pcvpc::runner {
namespace {
constexpr double kNotSinkingMps = -0.1;  // v_z at or above: not descending [m/s]
constexpr std::int8_t kCauseTimeout = 1;  // truth_t autopilot_failsafe_cause: CONTROL timeout
constexpr double kGroundBandM = 0.01;     // on the ground within this of the resting height [m]
}  // namespace

StopMonitor::StopMonitor(std::int64_t start_utime, double ground_z_m)
    : start_utime_(start_utime), ground_z_m_(ground_z_m) {}

void StopMonitor::enter(double t_s, const std::string& by) {
  if (pending_entry_ || !armed_s_ || t_s < *armed_s_) return;
  if (rec_ && !rec_->resumed) return;  // in a stop already (or landed)
  pending_entry_ = by;
}

void StopMonitor::observe(const std::string& channel, std::int64_t utime, const void* data,
                          int size) {
  transport::InputCounters scratch;
  const double t_s = 1e-6 * static_cast<double>(utime - start_utime_);
  if (channel == transport::kReference) {
    const auto r = transport::decodeChecked<reference_t>(data, size, transport::kNoReceiverClock,
                                                         &scratch);
    if (!r) return;
    const double elapsed_since_start_s = 1e-6 * static_cast<double>(r->utime - start_utime_);
    if (!armed_s_) armed_s_ = elapsed_since_start_s - r->mission_time_s;
    // Rounded to the microsecond the stamps carry (the difference of doubles is noise below).
    lateness_s_ = std::round((elapsed_since_start_s - *armed_s_ - r->mission_time_s) * 1e6) / 1e6;
    return;
  }
  if (channel == transport::kControl) {
    const auto c = transport::decodeChecked<control_cmd_t>(data, size, transport::kNoReceiverClock,
                                                           &scratch);
    if (!c) return;
    const bool flying_mission =
        c->mode == control_cmd_t::MODE_MPC || c->mode == control_cmd_t::MODE_PLAN_HOLD;
    if (flying_mission && rec_ && !rec_->resumed && !rec_->touched_down && !pending_entry_) {
      rec_->resumed = true;
      rec_->resume_s = t_s;
      rec_->descent_announced = announced_descent_s_.has_value();
      resumed_.push_back(finished(*rec_));
      announced_descent_s_.reset();
    }
    if (c->mode == control_cmd_t::MODE_VELOCITY_HOLD) enter(t_s, "velocity hold");
    if (c->mode == control_cmd_t::MODE_FAILSAFE) enter(t_s, "controller failsafe");
    if (c->mode == control_cmd_t::MODE_VELOCITY_HOLD &&
        c->failsafe_phase >= control_cmd_t::PHASE_DESCEND && !announced_descent_s_ &&
        ((rec_ && !rec_->resumed) || pending_entry_)) {
      announced_descent_s_ = t_s;
    }
    return;
  }
  if (channel != sim::kSimTruth) return;
  const auto m =
      transport::decodeChecked<truth_t>(data, size, transport::kNoReceiverClock, &scratch);
  if (!m) return;
  // The autopilot's own failsafe on a CONTROL timeout shows as a new entry in its counter.
  if (m->autopilot_failsafe_entries > sim_entries_seen_) {
    sim_entries_seen_ = m->autopilot_failsafe_entries;
    if (m->autopilot_failsafe_cause == kCauseTimeout) enter(t_s, "autopilot timeout");
  }
  if (((rec_ && !rec_->resumed) || pending_entry_) && !announced_descent_s_ &&
      m->autopilot_descending) {
    announced_descent_s_ = t_s;
  }
  Sample s;
  s.t_s = t_s;
  s.p_w = model::Vec3(m->p_w[0], m->p_w[1], m->p_w[2]);
  s.v_w = model::Vec3(m->v_w[0], m->v_w[1], m->v_w[2]);
  const model::Quat q = model::fromWxyz(m->q_wb);
  s.tilt_deg = model::tiltDeg(q);

  // On the ground (contact zeroes the velocity) nothing counts towards the flight before landing.
  // Within kGroundBandM of the ground height: a vehicle resting on its legs settles a little above
  // it, and a sample a millimetre up would otherwise read as a flight with zero speed.
  const bool on_ground = s.p_w.z() <= ground_z_m_ + kGroundBandM;
  const bool landed = rec_ && rec_->touched_down;
  if (armed_s_ && !landed && !on_ground) {
    min_z_since_arming_ = std::min(min_z_since_arming_, s.p_w.z());
    if (s.v_w.z() >= kNotSinkingMps) {
      last_not_sinking_s_ = t_s;
      min_z_until_not_sinking_ = min_z_since_arming_;
    }
    if (!announced_descent_s_) min_z_until_announced_ = min_z_since_arming_;
  }
  if (pending_entry_) {
    StopRecord r;
    r.entry_s = t_s;
    r.entry_by = *pending_entry_;
    r.entry_p_w = s.p_w;
    r.entry_speed_mps = std::hypot(s.v_w.x(), s.v_w.y());
    min_z_until_entry_ = min_z_since_arming_;
    rec_ = r;
    pending_entry_.reset();
  }
  if (rec_ && !rec_->touched_down && !rec_->resumed) {
    rec_->max_tilt_after_entry_deg = std::max(rec_->max_tilt_after_entry_deg, s.tilt_deg);
    const Sample& before = prev_ ? *prev_ : s;
    if (on_ground && before.p_w.z() > ground_z_m_ + kGroundBandM) {
      rec_->touched_down = true;
      rec_->touchdown_s = t_s;
      rec_->touchdown_p_w = before.p_w;
      rec_->touchdown_horizontal_mps = std::hypot(before.v_w.x(), before.v_w.y());
      rec_->touchdown_vertical_mps = std::max(0.0, -before.v_w.z());
      rec_->touchdown_tilt_deg = before.tilt_deg;
    }
    const model::Vec3 end = rec_->touched_down ? rec_->touchdown_p_w : s.p_w;
    rec_->drift_m = std::hypot(end.x() - rec_->entry_p_w.x(), end.y() - rec_->entry_p_w.y());
  }
  prev_ = s;
}

std::vector<StopRecord> StopMonitor::stops() const {
  std::vector<StopRecord> out = resumed_;
  if (rec_ && !rec_->resumed) {
    StopRecord r = *rec_;
    r.descent_announced = announced_descent_s_.has_value();
    out.push_back(finished(r));
  }
  return out;
}

StopRecord StopMonitor::finished(StopRecord r) const {
  if (r.resumed) {  // no landing: everything up to the resume counts
    r.landing_phase_s = r.resume_s;
    r.min_altitude_before_landing_m = min_z_since_arming_;
    return r;
  }
  const double announced = announced_descent_s_.value_or(r.entry_s);
  if (announced >= last_not_sinking_s_) {
    r.landing_phase_s = announced;
    r.min_altitude_before_landing_m =
        announced_descent_s_ ? min_z_until_announced_ : min_z_until_entry_;
  } else {
    r.landing_phase_s = last_not_sinking_s_;
    r.min_altitude_before_landing_m = min_z_until_not_sinking_;
  }
  return r;
}

std::optional<double> StopMonitor::lateness_s() const { return lateness_s_; }

}  // namespace pcvpc::runner
