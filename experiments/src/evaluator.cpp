#include "pcvpc/experiments/evaluator.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "pcvpc/bench/bench.hpp"
#include "pcvpc/experiments/report.hpp"
#include "pcvpc/model/quaternion.hpp"
#include "pcvpc/sim/truth_channel.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"

namespace pcvpc::experiments {

ImageBounds ImageBounds::of(const model::CameraIntrinsics& camera,
                            const controller::OcpParams& ocp) {
  ImageBounds b;
  b.edge_min = {(-0.5 - camera.cx_px) / camera.fx_px, (-0.5 - camera.cy_px) / camera.fy_px};
  b.edge_max = {(camera.width_px - 0.5 - camera.cx_px) / camera.fx_px,
                (camera.height_px - 0.5 - camera.cy_px) / camera.fy_px};
  b.fov_min = ocp.s_min;
  b.fov_max = ocp.s_max;
  return b;
}

double ImageBounds::marginToEdge(double s_x, double s_y) const {
  return std::min({s_x - edge_min.x(), edge_max.x() - s_x, s_y - edge_min.y(), edge_max.y() - s_y});
}

double ImageBounds::beyondFov(double s_x, double s_y) const {
  return std::max(
      {0.0, s_x - fov_max.x(), fov_min.x() - s_x, s_y - fov_max.y(), fov_min.y() - s_y});
}

namespace {

constexpr int kDigits = 6;  // significant digits of the summary's numbers

}  // namespace

bool EvaluationSpec::isExcused(double t_s) const {
  return std::any_of(excused.begin(), excused.end(),
                     [t_s](const sim::TimeWindow& w) { return w.contains(t_s); });
}

FlightEvaluator::FlightEvaluator(const EvaluationSpec& spec) : spec_(spec) {}

std::shared_ptr<FlightEvaluator> FlightEvaluator::restored(const EvaluationSpec& spec,
                                                           std::vector<TrackPoint> track,
                                                           std::vector<FeaturePoint> features) {
  auto e = std::make_shared<FlightEvaluator>(spec);
  e->track_ = std::move(track);
  e->features_ = std::move(features);
  return e;
}

double FlightEvaluator::sinceStart(std::int64_t utime) const {
  return t0_ >= 0 ? 1e-6 * static_cast<double>(utime - t0_) : 0.0;
}

void FlightEvaluator::observe(const std::string& channel, std::int64_t utime, const void* data,
                              int size) {
  transport::InputCounters c;
  if (channel == sim::kSimTruth) {
    const auto m = transport::decodeChecked<truth_t>(data, size, utime, &c);
    if (!m) return;
    if (t0_ < 0) t0_ = m->utime;
    TrackPoint p{};
    p.t_s = 1e-6 * static_cast<double>(m->utime - t0_);
    p.p_w = model::Vec3(m->p_w[0], m->p_w[1], m->p_w[2]);
    p.v_w = model::Vec3(m->v_w[0], m->v_w[1], m->v_w[2]);
    p.q_wb = model::fromWxyz(m->q_wb);
    p.yaw_rad = model::yawOf(p.q_wb);
    p.s_x = m->s_true[0];
    p.s_y = m->s_true[1];
    p.d = m->d_true;
    p.in_view = m->tag_in_view;
    p.has_ref = false;
    p.tracking_error_m = std::nan("");
    p.mission_time_s = std::nan("");
    if (have_ref_) {
      p.mission_time_s = ref_mission_s_ + 1e-6 * static_cast<double>(m->utime - ref_utime_);
      if (spec_.kind == EvaluationSpec::Kind::kTrajectory && spec_.trajectory) {
        p.p_ref_w = spec_.trajectory->sample(p.mission_time_s).p_w;
        p.has_ref = true;
        p.tracking_error_m = (p.p_w - p.p_ref_w).norm();
      }
    }
    track_.push_back(p);
  } else if (channel == transport::kTag) {
    const auto m = transport::decodeChecked<tag_detection_t>(data, size, utime, &c);
    if (!m) return;
    ++frames_;
    if (m->detected) {
      ++detections_;
      if (last_frame_utime_ >= 0 && last_detect_utime_ != last_frame_utime_) {
        // End of a lost stretch: from the first missed frame to this detection.
        lost_stretches_.emplace_back(sinceStart(lost_start_utime_), sinceStart(m->utime));
      }
      last_detect_utime_ = m->utime;
      TagUsePoint use;
      use.t_s = sinceStart(m->utime);
      use.landmark_tags = m->landmark_tags;
      for (const detected_tag_t& t : m->tags) {
        if (t.in_landmark) use.mask |= std::uint64_t{1} << (static_cast<unsigned>(t.tag_id) % 64u);
      }
      tag_use_.push_back(use);
      const double nz = m->bearing[2];
      if (nz > 1e-6) {
        features_.push_back(
            {sinceStart(m->utime), m->bearing[0] / nz, m->bearing[1] / nz, m->distance});
      }
    } else {
      if (!spec_.isExcused(sinceStart(m->utime))) ++judged_missed_frames_;
      if (last_frame_utime_ < 0 || last_detect_utime_ == last_frame_utime_) {
        lost_start_utime_ = m->utime;  // first missed frame of a stretch
      }
    }
    last_frame_utime_ = m->utime;
  } else if (channel == transport::kMpcPlan) {
    const auto m = transport::decodeChecked<mpc_plan_t>(data, size, utime, &c);
    if (!m) return;
    solve_ms_.push_back(m->solve_ms);
    min_plan_margin_ = std::min(min_plan_margin_, m->min_image_margin);
    solver_failures_ = std::max(solver_failures_, m->failures);
  } else if (channel == transport::kReference) {
    const auto m = transport::decodeChecked<reference_t>(data, size, utime, &c);
    if (!m) return;
    have_ref_ = true;
    ref_utime_ = m->utime;
    ref_mission_s_ = m->mission_time_s;
  } else if (channel == transport::kControl) {
    const auto m = transport::decodeChecked<control_cmd_t>(data, size, utime, &c);
    if (!m) return;
    // Either failsafe law: the autopilot's (MODE_FAILSAFE) or the controller's velocity hold.
    if (have_ref_ && (m->mode == control_cmd_t::MODE_FAILSAFE ||
                      m->mode == control_cmd_t::MODE_VELOCITY_HOLD)) {
      ++failsafe_;
      if (!spec_.isExcused(sinceStart(m->utime))) ++judged_failsafe_;
    }
  } else if (channel == transport::kSimStatus) {
    const auto m = transport::decodeChecked<sim_status_t>(data, size, utime, &c);
    if (!m) return;
    sim_state_ = m->state == sim_status_t::STATE_FAILED     ? "failed"
                 : m->state == sim_status_t::STATE_FINISHED ? "finished"
                                                            : "running";
    sim_reason_ = m->reason;
  }
  (void)utime;
}

namespace {

/// What the truth track says, whatever the mission: over the whole track (reported) and outside
/// the excused windows (judged).
struct TrackStats {
  double min_alt = 1e9, max_dz = 0, min_margin = 1e9, sum_s = 0, sum_e2 = 0, max_e = 0;
  double max_beyond_fov = 0;
  double max_tilt_deg = 0;
  int n_e = 0;  ///< samples with a tracking error (mission clock running)
  bool left_image = false;
  double judged_min_alt = 1e9, judged_max_e = 0;
  bool judged_left_image = false;
};

TrackStats trackStats(const std::vector<TrackPoint>& track, const EvaluationSpec& spec) {
  TrackStats t;
  const double z0 = track.front().p_w.z();
  for (const auto& p : track) {
    const bool judged = !spec.isExcused(p.t_s);
    t.min_alt = std::min(t.min_alt, p.p_w.z());
    t.max_dz = std::max(t.max_dz, std::abs(p.p_w.z() - z0));
    const double up_z = (p.q_wb * model::Vec3::UnitZ()).z();
    t.max_tilt_deg = std::max(t.max_tilt_deg, std::acos(std::clamp(up_z, -1.0, 1.0)) * 180 / M_PI);
    const double margin = spec.image.marginToEdge(p.s_x, p.s_y);
    t.min_margin = std::min(t.min_margin, p.in_view ? margin : std::min(margin, 0.0));
    if (!p.in_view) t.left_image = true;
    t.max_beyond_fov = std::max(t.max_beyond_fov, spec.image.beyondFov(p.s_x, p.s_y));
    t.sum_s += std::hypot(p.s_x, p.s_y);
    if (std::isfinite(p.tracking_error_m)) {
      t.sum_e2 += p.tracking_error_m * p.tracking_error_m;
      t.max_e = std::max(t.max_e, p.tracking_error_m);
      ++t.n_e;
      if (judged) t.judged_max_e = std::max(t.judged_max_e, p.tracking_error_m);
    }
    if (judged) {
      t.judged_min_alt = std::min(t.judged_min_alt, p.p_w.z());
      if (!p.in_view) t.judged_left_image = true;
    }
  }
  return t;
}

/// The longest part of the stretch [a, b] outside every window [s].
double longestOutside(double a, double b, std::vector<sim::TimeWindow> windows) {
  std::sort(windows.begin(), windows.end(),
            [](const sim::TimeWindow& x, const sim::TimeWindow& y) { return x.t0_s < y.t0_s; });
  double longest = 0, from = a;
  for (const sim::TimeWindow& w : windows) {
    if (w.t1_s <= from) continue;
    if (w.t0_s >= b) break;
    longest = std::max(longest, std::min(w.t0_s, b) - from);
    from = std::max(from, w.t1_s);
  }
  return std::max(longest, b - from);
}

/// Gate reaching: time to converge, average speed, final error; why it failed, if it did.
/// Excused samples neither start nor break convergence.
void judgeGateReach(const std::vector<TrackPoint>& track, const EvaluationSpec& spec,
                    int judged_missed, FlightSummary* s, std::vector<std::string>* why) {
  // Converged: within the ball and slow, and staying so until the end of the run.
  int first_ok = -1;
  for (std::size_t i = 0; i < track.size(); ++i) {
    if (spec.isExcused(track[i].t_s)) continue;
    const bool ok = (track[i].p_w - spec.goal_p_w).norm() < spec.converge_pos_m &&
                    track[i].v_w.norm() < spec.converge_vel_mps;
    if (ok && first_ok < 0) first_ok = static_cast<int>(i);
    if (!ok) first_ok = -1;
  }
  s->final_position_error_m = (track.back().p_w - spec.goal_p_w).norm();
  // Timed on the mission clock: from the controller's arming (the first REFERENCE), not from the
  // start of the run, in which the vehicle hovers until the stack is ready. A track without any
  // REFERENCE is timed from its start.
  const auto n = static_cast<int>(track.size());
  int start = 0;
  while (start < n && !std::isfinite(track[static_cast<std::size_t>(start)].mission_time_s))
    ++start;
  if (start == n) start = 0;
  const auto missionTime = [&](int i) {
    const TrackPoint& p = track[static_cast<std::size_t>(i)];
    return std::isfinite(p.mission_time_s) ? p.mission_time_s : p.t_s;
  };
  if (first_ok >= 0 && first_ok < start) first_ok = start;  // converged before the mission began
  if (first_ok >= 0) {
    s->time_to_converge_s = missionTime(first_ok);
    double len = 0;
    for (int i = start + 1; i <= first_ok; ++i) {
      len += (track[static_cast<std::size_t>(i)].p_w - track[static_cast<std::size_t>(i - 1)].p_w)
                 .norm();
    }
    s->average_speed_mps = s->time_to_converge_s > 0 ? len / s->time_to_converge_s : 0.0;
  }
  if (first_ok < 0 || s->time_to_converge_s > spec.converge_time_limit_s) {
    why->push_back("not converged within " + num(spec.converge_time_limit_s, kDigits) +
                   " s (final error " + num(s->final_position_error_m, kDigits) + " m)");
  }
  if (spec.require_every_frame && judged_missed > 0) {
    why->push_back("tag missed in " + std::to_string(judged_missed) + " of " +
                   std::to_string(s->frames) + " frames" +
                   (spec.excused.empty() ? "" : " (outside the excused windows)"));
  }
}

/// Trajectory tracking: why it failed, if it did.
void judgeTrajectory(const TrackStats& t, const EvaluationSpec& spec, const FlightSummary& s,
                     int judged_failsafe, std::vector<std::string>* why) {
  if (t.n_e == 0) why->push_back("mission never started");
  if (t.judged_max_e > spec.max_tracking_error_m)
    why->push_back("tracking error " + num(t.judged_max_e, kDigits) + " m");
  if (s.judged_tag_lost_longest_s > spec.max_tag_lost_s)
    why->push_back("tag lost " + num(s.judged_tag_lost_longest_s, kDigits) + " s");
  if (t.judged_left_image) why->push_back("tag left the image");
  if (judged_failsafe > 0) why->push_back("controller in failsafe");
}

}  // namespace

FlightSummary FlightEvaluator::summary() const {
  FlightSummary s;
  s.scenario = spec_.scenario;
  s.frames = frames_;
  s.detections = detections_;
  s.sim_state = sim_state_;
  s.sim_reason = sim_reason_;
  bench::Samples solve;
  for (double v : solve_ms_) solve.add(v);
  s.solve_p50_ms = solve_ms_.empty() ? 0.0 : solve.percentile(50);
  s.solve_p99_ms = solve_ms_.empty() ? 0.0 : solve.percentile(99);
  s.solve_max_ms = solve_ms_.empty() ? 0.0 : solve.max();
  s.solver_failures = solver_failures_;
  s.failsafe_commands = failsafe_;
  s.min_plan_fov_margin = solve_ms_.empty() ? 0.0 : min_plan_margin_;
  std::vector<std::pair<double, double>> lost = lost_stretches_;
  if (last_frame_utime_ >= 0 && last_detect_utime_ != last_frame_utime_) {
    // Lost until the end: up to one frame period after the last missed frame.
    lost.emplace_back(sinceStart(lost_start_utime_), sinceStart(last_frame_utime_) + 1.0 / 30.0);
  }
  for (const auto& [a, b] : lost) {
    s.tag_lost_total_s += b - a;
    s.tag_lost_longest_s = std::max(s.tag_lost_longest_s, b - a);
    s.judged_tag_lost_longest_s =
        std::max(s.judged_tag_lost_longest_s, longestOutside(a, b, spec_.excused));
  }
  if (track_.empty()) {
    s.reason = "no truth samples";
    return s;
  }
  s.duration_s = track_.back().t_s;

  const TrackStats t = trackStats(track_, spec_);
  s.max_altitude_change_m = t.max_dz;
  s.max_tilt_deg = t.max_tilt_deg;
  s.min_true_fov_margin = t.min_margin;
  s.max_true_fov_violation = t.max_beyond_fov;
  s.mean_abs_s = t.sum_s / static_cast<double>(track_.size());
  s.tracking_rmse_m = t.n_e > 0 ? std::sqrt(t.sum_e2 / t.n_e) : 0.0;
  s.tracking_max_m = t.max_e;

  std::vector<std::string> why;
  if (sim_state_ == "failed") why.push_back("sim failed: " + sim_reason_);
  if (t.judged_min_alt < spec_.min_altitude_m)
    why.push_back("altitude below " + num(spec_.min_altitude_m, kDigits) + " m");
  if (spec_.kind == EvaluationSpec::Kind::kGateReach) {
    judgeGateReach(track_, spec_, judged_missed_frames_, &s, &why);
  } else {
    judgeTrajectory(t, spec_, s, judged_failsafe_, &why);
  }
  if (frames_ == 0) why.push_back("no camera frames processed");
  for (const auto& w : why) s.reason += (s.reason.empty() ? "" : "; ") + w;
  s.success = why.empty();
  return s;
}

std::string FlightSummary::toJson() const {
  std::ostringstream o;
  o << "{\"scenario\": " << jsonString(scenario)
    << ", \"success\": " << (success ? "true" : "false") << ", \"reason\": " << jsonString(reason)
    << ", \"duration_s\": " << num(duration_s, kDigits)
    << ", \"time_to_converge_s\": " << num(time_to_converge_s, kDigits)
    << ", \"average_speed_mps\": " << num(average_speed_mps, kDigits)
    << ", \"final_position_error_m\": " << num(final_position_error_m, kDigits)
    << ", \"tracking_rmse_m\": " << num(tracking_rmse_m, kDigits)
    << ", \"tracking_max_m\": " << num(tracking_max_m, kDigits)
    << ", \"max_altitude_change_m\": " << num(max_altitude_change_m, kDigits)
    << ", \"min_plan_fov_margin\": " << num(min_plan_fov_margin, kDigits)
    << ", \"min_true_fov_margin\": " << num(min_true_fov_margin, kDigits)
    << ", \"max_true_fov_violation\": " << num(max_true_fov_violation, kDigits)
    << ", \"tag_lost_total_s\": " << num(tag_lost_total_s, kDigits)
    << ", \"tag_lost_longest_s\": " << num(tag_lost_longest_s, kDigits)
    << ", \"judged_tag_lost_longest_s\": " << num(judged_tag_lost_longest_s, kDigits)
    << ", \"frames\": " << frames << ", \"detections\": " << detections
    << ", \"solve_p50_ms\": " << num(solve_p50_ms, kDigits)
    << ", \"solve_p99_ms\": " << num(solve_p99_ms, kDigits)
    << ", \"solve_max_ms\": " << num(solve_max_ms, kDigits)
    << ", \"solver_failures\": " << solver_failures
    << ", \"failsafe_commands\": " << failsafe_commands
    << ", \"max_tilt_deg\": " << num(max_tilt_deg, kDigits)
    << ", \"mean_abs_s\": " << num(mean_abs_s, kDigits)
    << ", \"sim_state\": " << jsonString(sim_state)
    << ", \"sim_reason\": " << jsonString(sim_reason) << "}";
  return o.str();
}

double maxTiltFromDeg(const FlightEvaluator& e, double from_s) {
  double max_deg = 0.0;
  for (const TrackPoint& p : e.track()) {
    if (p.t_s < from_s) continue;
    const double up_z = (p.q_wb * model::Vec3::UnitZ()).z();
    max_deg = std::max(max_deg, std::acos(std::clamp(up_z, -1.0, 1.0)) * 180.0 / M_PI);
  }
  return max_deg;
}

}  // namespace pcvpc::experiments
