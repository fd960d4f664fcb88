#include "pcvpc/evaluation/gate_course.hpp"

#include <algorithm>
#include <cmath>

namespace pcvpc::evaluation {

CourseWorld courseWorld(const sim::Scenario& scenario) {
  CourseWorld c;
  for (const std::string& name : scenario.landmark_order) {
    const sim::Landmark* l = scenario.findLandmark(name);
    if (l == nullptr || !l->has_gate || l->tags.empty()) continue;
    GateGeometry g;
    g.name = l->name;
    g.p_w = l->p_w;
    g.q_wl = l->q_wl.normalized();
    g.inner_m = l->gate.inner_m;
    c.gates.push_back(g);
    c.tags_w.push_back(l->tagPose(0).p_w);
  }
  return c;
}

namespace {

/// True image coordinates of point p_w from the body pose of `tp`; false when behind the camera.
bool imageOf(const TrackPoint& tp, const model::CameraMount& mount, const model::Vec3& p_w,
             model::Vec2* s, double* d) {
  const model::Quat q_wc = tp.q_wb * mount.q_bc;
  const model::Vec3 p_c = q_wc.conjugate() * (p_w - (tp.p_w + tp.q_wb * mount.p_cb_b));
  *d = p_c.norm();
  if (!(p_c.z() > 1e-6)) return false;
  *s = model::Vec2(p_c.x() / p_c.z(), p_c.y() / p_c.z());
  return true;
}

/// Evaluator time at which the mission clock read 0 (none before the first REFERENCE).
std::optional<double> missionStart(const std::vector<TrackPoint>& track) {
  for (const TrackPoint& p : track) {
    if (std::isfinite(p.mission_time_s)) return p.t_s - p.mission_time_s;
  }
  return std::nullopt;
}

/// The current target along the truth in [t_start, t_end], its blind stretches and its image on
/// the approaches.
void judgeVisibility(const std::vector<TrackPoint>& track, const EvaluationSpec& spec,
                     double t_start, double t_end, CourseJudgement* j) {
  const std::vector<model::Vec3>& tags = spec.gate_tags_w;
  if (tags.empty()) return;
  std::size_t target = 0;
  double lost_since = std::nan("");  ///< start of the current blind stretch (NaN: in view)
  double sum_s = 0.0;
  int n_s = 0;
  const auto blind = [&](double a, double b) {
    j->blind_s_max = std::max(j->blind_s_max.value_or(0.0), b - a);
    j->judged_blind_s_max = std::max(j->judged_blind_s_max, longestOutside(a, b, spec.excused));
  };
  for (const TrackPoint& p : track) {
    if (p.t_s < t_start || p.t_s > t_end) continue;
    if (!j->blind_s_max) j->blind_s_max = 0.0;  // a sample in the window: the bound is defined
    const auto inView = [&](std::size_t k, model::Vec2* sk, double* dk) {
      return imageOf(p, spec.camera_mount, tags[k], sk, dk) &&
             spec.image.marginToEdge(sk->x(), sk->y()) >= 0;
    };
    model::Vec2 s;
    double d = 0.0;
    bool visible = inView(target, &s, &d);
    if (!visible && target + 1 < tags.size() && d < spec.handover_distance_m) {
      model::Vec2 s_next;
      double d_next = 0.0;
      if (inView(target + 1, &s_next, &d_next)) {
        ++target;
        s = s_next;
        d = d_next;
        visible = true;
      }
    }
    if (!visible) {
      if (std::isnan(lost_since)) lost_since = p.t_s;
      continue;
    }
    if (!std::isnan(lost_since)) blind(lost_since, p.t_s);
    lost_since = std::nan("");
    sum_s += s.norm();
    ++n_s;
    if (d > spec.handover_distance_m) {  // on the approach, not in a gate's passage
      const double margin = spec.image.marginToEdge(s.x(), s.y());
      j->min_fov_margin = std::min(j->min_fov_margin.value_or(margin), margin);
      const double beyond = spec.image.beyondFov(s.x(), s.y());
      j->max_true_fov_violation = std::max(j->max_true_fov_violation.value_or(beyond), beyond);
    }
  }
  if (!std::isnan(lost_since)) blind(lost_since, t_end);
  if (n_s > 0) j->mean_abs_s = sum_s / n_s;
}

}  // namespace

CourseJudgement judgeCourse(const std::vector<TrackPoint>& track, const EvaluationSpec& spec) {
  CourseJudgement j;
  std::vector<TrackSample> samples;
  samples.reserve(track.size());
  for (const TrackPoint& p : track) samples.push_back({p.t_s, p.p_w});
  j.crossings = gateCrossings(samples, spec.gates);
  for (const GateCrossing& c : j.crossings) {
    if (!c.inside) break;
    ++j.gates_inside;
  }
  j.flown = courseFlown(j.crossings, spec.gates.size());
  j.t_end_s = j.flown ? j.crossings.back().t_s : (track.empty() ? 0.0 : track.back().t_s);
  const std::optional<double> t0 = missionStart(track);
  if (j.flown && t0) j.course_time_s = j.t_end_s - *t0;
  for (const TrackPoint& p : track) {
    if (p.t_s > j.t_end_s || spec.isExcused(p.t_s)) continue;
    j.min_altitude_m = std::min(j.min_altitude_m.value_or(p.p_w.z()), p.p_w.z());
  }
  judgeVisibility(track, spec, t0.value_or(0.0), j.t_end_s, &j);
  return j;
}

}  // namespace pcvpc::evaluation
