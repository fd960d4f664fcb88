#include "pcvpc/evaluation/evaluator.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "pcvpc/bench/bench.hpp"
#include "pcvpc/evaluation/gate_course.hpp"
#include "pcvpc/evaluation/report.hpp"
#include "pcvpc/evaluation/verdict.hpp"
#include "pcvpc/model/quaternion.hpp"
#include "pcvpc/sim/truth_channel.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"

namespace pcvpc::evaluation {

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

constexpr int kDigits = 6;        // significant digits of the summary's numbers
constexpr int kReasonDigits = 3;  // of the numbers in a reason

}  // namespace

const char* kindName(MissionKind kind) {
  switch (kind) {
    case MissionKind::kGateReach:
      return "gate_reach";
    case MissionKind::kTrajectory:
      return "trajectory";
    case MissionKind::kGateCourse:
      return "gate_course";
    case MissionKind::kOrbit:
      return "orbit";
  }
  return "unknown";
}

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
    // A landmark behind the camera has no image coordinates (the sim keeps s_true finite there).
    const bool in_front = (model::fromWxyz(m->q_cl) * model::Vec3::UnitZ()).z() > 1e-6;
    p.s_x = in_front ? m->s_true[0] : std::nan("");
    p.s_y = in_front ? m->s_true[1] : std::nan("");
    p.d = m->d_true;
    p.in_view = m->tag_in_view;
    p.has_ref = false;
    p.tracking_error_m = std::nan("");
    p.mission_time_s = std::nan("");
    if (have_ref_) {
      p.mission_time_s = ref_mission_s_ + 1e-6 * static_cast<double>(m->utime - ref_utime_);
      if (spec_.kind != MissionKind::kGateReach && spec_.trajectory) {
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
    min_plan_margin_ =
        std::min(min_plan_margin_.value_or(m->min_image_margin), m->min_image_margin);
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
    if (have_ref_ &&
        (m->mode == control_cmd_t::MODE_FAILSAFE || m->mode == control_cmd_t::MODE_VELOCITY_HOLD)) {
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

namespace {

/// The larger of `a` (none: nothing seen yet) and `v`.
void keepMax(std::optional<double>* a, double v) { *a = std::max(a->value_or(v), v); }
void keepMin(std::optional<double>* a, double v) { *a = std::min(a->value_or(v), v); }

/// What the truth track says, whatever the mission: over the whole track (reported) and outside
/// the excused windows (judged). Image quantities only over samples with the landmark in front
/// of the camera; tracking quantities only over samples with a reference.
struct TrackStats {
  double max_dz = 0, max_tilt_deg = 0;
  std::optional<double> min_margin, max_beyond_fov;
  double sum_s = 0;
  int n_s = 0;  ///< samples with the landmark in front of the camera
  double sum_e2 = 0, max_e = 0;
  int n_e = 0;  ///< samples with a tracking error (mission clock running)
  std::optional<double> judged_min_alt;
  double judged_max_e = 0;
  bool judged_left_image = false;
};

TrackStats trackStats(const std::vector<TrackPoint>& track, const EvaluationSpec& spec) {
  TrackStats t;
  const double z0 = track.front().p_w.z();
  for (const auto& p : track) {
    const bool judged = !spec.isExcused(p.t_s);
    t.max_dz = std::max(t.max_dz, std::abs(p.p_w.z() - z0));
    t.max_tilt_deg = std::max(t.max_tilt_deg, model::tiltDeg(p.q_wb));
    if (std::isfinite(p.s_x) && std::isfinite(p.s_y)) {
      const double margin = spec.image.marginToEdge(p.s_x, p.s_y);
      keepMin(&t.min_margin, p.in_view ? margin : std::min(margin, 0.0));
      keepMax(&t.max_beyond_fov, spec.image.beyondFov(p.s_x, p.s_y));
      t.sum_s += std::hypot(p.s_x, p.s_y);
      ++t.n_s;
    }
    if (std::isfinite(p.tracking_error_m)) {
      t.sum_e2 += p.tracking_error_m * p.tracking_error_m;
      t.max_e = std::max(t.max_e, p.tracking_error_m);
      ++t.n_e;
      if (judged) t.judged_max_e = std::max(t.judged_max_e, p.tracking_error_m);
    }
    if (judged) {
      keepMin(&t.judged_min_alt, p.p_w.z());
      if (!p.in_view) t.judged_left_image = true;
    }
  }
  return t;
}

std::string num3(double v) { return num(v, kReasonDigits); }

/// The altitude bound, over the judged samples (`min_alt_m`: their lowest altitude).
void judgeAltitude(const std::optional<double>& min_alt_m, const EvaluationSpec& spec,
                   std::vector<std::string>* why) {
  if (min_alt_m && *min_alt_m < spec.min_altitude_m)
    why->push_back("altitude below " + num3(spec.min_altitude_m) + " m");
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
    const double t = missionTime(first_ok);
    s->time_to_converge_s = t;
    double len = 0;
    for (int i = start + 1; i <= first_ok; ++i) {
      len += (track[static_cast<std::size_t>(i)].p_w - track[static_cast<std::size_t>(i - 1)].p_w)
                 .norm();
    }
    if (t > 0) s->average_speed_mps = len / t;  // converged at the start: no speed to speak of
  }
  if (!s->time_to_converge_s || *s->time_to_converge_s > spec.converge_time_limit_s) {
    why->push_back("not converged within " + num3(spec.converge_time_limit_s) + " s (final error " +
                   num3(*s->final_position_error_m) + " m)");
  }
  if (spec.require_every_frame && judged_missed > 0) {
    why->push_back("tag missed in " + std::to_string(judged_missed) + " of " +
                   std::to_string(s->frames) + " frames" +
                   (spec.excused.empty() ? "" : " (outside the excused windows)"));
  }
}

/// Trajectory tracking and orbits: why it failed, if it did.
void judgeTrajectory(const TrackStats& t, const EvaluationSpec& spec, const FlightSummary& s,
                     int judged_failsafe, std::vector<std::string>* why) {
  if (t.n_e == 0) why->push_back("mission never started");
  if (t.judged_max_e > spec.max_tracking_error_m)
    why->push_back("tracking error " + num3(t.judged_max_e) + " m");
  const double lost = s.judged_tag_lost_longest_s.value_or(0.0);
  if (lost > spec.max_tag_lost_s) {
    why->push_back((spec.kind == MissionKind::kOrbit ? "landmark lost " : "tag lost ") +
                   num3(lost) + " s");
  }
  if (t.judged_left_image) why->push_back("tag left the image");
  if (judged_failsafe > 0) why->push_back("controller in failsafe");
}

/// A gate course: its crossings, the current target's visibility and the altitude up to the last
/// gate; the image quantities of the summary become the current target's.
void judgeGateCourse(const std::vector<TrackPoint>& track, const EvaluationSpec& spec,
                     FlightSummary* s, std::vector<std::string>* why) {
  const CourseJudgement c = judgeCourse(track, spec);
  s->gates = static_cast<int>(spec.gates.size());
  s->gates_inside = c.gates_inside;
  s->crossings = c.crossings;
  s->course_time_s = c.course_time_s;
  s->blind_s_max = c.blind_s_max;
  s->min_true_fov_margin = c.min_fov_margin;
  s->max_true_fov_violation = c.max_true_fov_violation;
  s->mean_abs_s = c.mean_abs_s;
  judgeAltitude(c.min_altitude_m, spec, why);
  if (spec.gates.empty()) why->push_back("the course has no gates");
  if (!c.flown && !spec.gates.empty()) {
    const std::size_t k = static_cast<std::size_t>(c.gates_inside);  // the first gate missed
    const std::string gate = "gate " + std::to_string(k + 1) + " missed (" +
                             (spec.gates[k].name.empty() ? "" : spec.gates[k].name + ": ");
    if (k < c.crossings.size()) {
      why->push_back(gate + "crossed " + num3(-c.crossings[k].margin_m) +
                     " m outside its opening)");
    } else {
      why->push_back(gate + "never crossed)");
    }
  }
  if (c.judged_blind_s_max > spec.max_blind_s) {
    why->push_back("current target out of view " + num3(c.judged_blind_s_max) + " s (bound " +
                   num3(spec.max_blind_s) + " s)");
  }
}

}  // namespace

FlightSummary FlightEvaluator::summary() const {
  FlightSummary s;
  s.scenario = spec_.scenario;
  s.kind = spec_.kind;
  s.frames = frames_;
  s.detections = detections_;
  s.sim_state = sim_state_;
  s.sim_reason = sim_reason_;
  if (!solve_ms_.empty()) {
    bench::Samples solve;
    for (double v : solve_ms_) solve.add(v);
    s.solve_p50_ms = solve.percentile(50);
    s.solve_p99_ms = solve.percentile(99);
    s.solve_max_ms = solve.max();
  }
  s.solver_failures = solver_failures_;
  s.failsafe_commands = failsafe_;
  s.min_plan_fov_margin = min_plan_margin_;
  if (frames_ > 0) {
    std::vector<std::pair<double, double>> lost = lost_stretches_;
    if (last_detect_utime_ != last_frame_utime_) {
      // Lost until the end: up to one frame period after the last missed frame.
      lost.emplace_back(sinceStart(lost_start_utime_), sinceStart(last_frame_utime_) + 1.0 / 30.0);
    }
    double total = 0, longest = 0, judged = 0;
    for (const auto& [a, b] : lost) {
      total += b - a;
      longest = std::max(longest, b - a);
      judged = std::max(judged, longestOutside(a, b, spec_.excused));
    }
    s.tag_lost_total_s = total;
    s.tag_lost_longest_s = longest;
    s.judged_tag_lost_longest_s = judged;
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
  if (t.n_s > 0) s.mean_abs_s = t.sum_s / t.n_s;
  if (t.n_e > 0) {
    s.tracking_rmse_m = std::sqrt(t.sum_e2 / t.n_e);
    s.tracking_max_m = t.max_e;
  }

  std::vector<std::string> why;
  if (sim_state_ == "failed") why.push_back("sim failed: " + sim_reason_);
  switch (spec_.kind) {
    case MissionKind::kGateReach:
      judgeAltitude(t.judged_min_alt, spec_, &why);
      judgeGateReach(track_, spec_, judged_missed_frames_, &s, &why);
      break;
    case MissionKind::kTrajectory:
    case MissionKind::kOrbit:
      judgeAltitude(t.judged_min_alt, spec_, &why);
      judgeTrajectory(t, spec_, s, judged_failsafe_, &why);
      break;
    case MissionKind::kGateCourse:
      judgeGateCourse(track_, spec_, &s, &why);
      break;
  }
  if (frames_ == 0) why.push_back("no camera frames processed");
  for (const auto& w : why) s.reason += (s.reason.empty() ? "" : "; ") + w;
  s.success = why.empty();
  return s;
}

std::string FlightSummary::toJson() const {
  std::ostringstream o;
  o << "{\"scenario\": " << jsonString(scenario) << ", \"kind\": \"" << kindName(kind) << "\""
    << ", \"success\": " << (success ? "true" : "false") << ", \"reason\": " << jsonString(reason)
    << ", \"verdict\": " << jsonString(verdictLine(*this))
    << ", \"duration_s\": " << num(duration_s, kDigits)
    << ", \"time_to_converge_s\": " << num(time_to_converge_s, kDigits)
    << ", \"average_speed_mps\": " << num(average_speed_mps, kDigits)
    << ", \"final_position_error_m\": " << num(final_position_error_m, kDigits)
    << ", \"tracking_rmse_m\": " << num(tracking_rmse_m, kDigits)
    << ", \"tracking_max_m\": " << num(tracking_max_m, kDigits);
  if (kind == MissionKind::kGateCourse) {
    o << ", \"gates\": " << gates << ", \"gates_inside\": " << gates_inside
      << ", \"crossing_margins_m\": [";
    for (std::size_t i = 0; i < crossings.size(); ++i)
      o << (i ? ", " : "") << num(crossings[i].margin_m, kDigits);
    o << "], \"course_time_s\": " << num(course_time_s, kDigits)
      << ", \"blind_s_max\": " << num(blind_s_max, kDigits);
  }
  o << ", \"max_altitude_change_m\": " << num(max_altitude_change_m, kDigits)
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

void RowTally::add(const FlightSummary& s) {
  successes += s.success;
  max_true_fov_violation = maxDefined(max_true_fov_violation, s.max_true_fov_violation);
  if (s.success) {
    max_true_fov_violation_successful =
        maxDefined(max_true_fov_violation_successful, s.max_true_fov_violation);
  }
}

double maxTiltFromDeg(const FlightEvaluator& e, double from_s) {
  double max_deg = 0.0;
  for (const TrackPoint& p : e.track()) {
    if (p.t_s < from_s) continue;
    max_deg = std::max(max_deg, model::tiltDeg(p.q_wb));
  }
  return max_deg;
}

}  // namespace pcvpc::evaluation
