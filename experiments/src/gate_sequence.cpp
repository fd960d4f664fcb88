#include "pcvpc/experiments/gate_sequence.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "pcvpc/experiments/course_bound.hpp"
#include "pcvpc/experiments/fastest_arc.hpp"
#include "pcvpc/experiments/outputs.hpp"
#include "pcvpc/experiments/parallel_trials.hpp"
#include "pcvpc/experiments/plots.hpp"
#include "pcvpc/experiments/success_rate.hpp"
#include "pcvpc/model/gate_course.hpp"
#include "pcvpc/params/params.hpp"

namespace pcvpc::experiments {

const std::vector<std::string>& gateSequenceCourses() {
  static const std::vector<std::string> k = {"slalom_3_gates", "loop_4_gates"};
  return k;
}

CourseWorld courseWorld(const sim::Scenario& scenario) {
  CourseWorld c;
  for (const std::string& name : scenario.landmark_order) {
    const sim::Landmark* l = scenario.findLandmark(name);
    if (l == nullptr || !l->has_gate || l->tags.empty()) continue;
    GateGeometry g;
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

}  // namespace

SequenceJudgement judgeSequence(const sim::Scenario& scenario, const std::vector<TrackPoint>& track,
                                const model::CameraMount& mount, const ImageBounds& image,
                                bool crashed, double handover_distance_m) {
  SequenceJudgement j;
  j.crashed = crashed;
  const CourseWorld course = courseWorld(scenario);
  std::vector<TrackSample> samples;
  double mission_t0 = std::numeric_limits<double>::quiet_NaN();
  for (const TrackPoint& p : track) {
    samples.push_back({p.t_s, p.p_w});
    if (std::isnan(mission_t0) && std::isfinite(p.mission_time_s)) {
      mission_t0 = p.t_s - p.mission_time_s;
    }
  }
  j.crossings = gateCrossings(samples, course.gates);
  for (const GateCrossing& c : j.crossings) {
    if (!c.inside) break;
    ++j.gates_inside;
  }
  const bool flown = courseFlown(j.crossings, course.gates.size());
  const double t_end = flown ? j.crossings.back().t_s : (track.empty() ? 0.0 : track.back().t_s);
  if (flown && std::isfinite(mission_t0)) j.course_time_s = t_end - mission_t0;

  // The current target along the truth, and its stretches out of view.
  j.min_fov_margin = std::numeric_limits<double>::infinity();
  std::size_t target = 0;
  double lost_since = std::numeric_limits<double>::quiet_NaN();
  const double t_start = std::isfinite(mission_t0) ? mission_t0 : 0.0;
  for (const TrackPoint& p : track) {
    if (p.t_s < t_start || p.t_s > t_end || course.tags_w.empty()) continue;
    model::Vec2 s;
    double d = 0.0;
    const auto inView = [&](std::size_t k, model::Vec2* sk, double* dk) {
      return imageOf(p, mount, course.tags_w[k], sk, dk) &&
             image.marginToEdge(sk->x(), sk->y()) >= 0;
    };
    bool visible = inView(target, &s, &d);
    if (!visible && target + 1 < course.tags_w.size() && d < handover_distance_m) {
      model::Vec2 s_next;
      double d_next = 0.0;
      if (inView(target + 1, &s_next, &d_next)) {
        ++target;
        s = s_next;
        d = d_next;
        visible = true;
      }
    }
    if (visible) {
      if (!std::isnan(lost_since)) j.blind_s_max = std::max(j.blind_s_max, p.t_s - lost_since);
      lost_since = std::numeric_limits<double>::quiet_NaN();
      if (d > handover_distance_m) {  // on the approach, not in a gate's passage
        j.min_fov_margin = std::min(j.min_fov_margin, image.marginToEdge(s.x(), s.y()));
        j.max_true_fov_violation =
            std::max(j.max_true_fov_violation, image.beyondFov(s.x(), s.y()));
      }
    } else if (std::isnan(lost_since)) {
      lost_since = p.t_s;
    }
  }
  if (!std::isnan(lost_since)) j.blind_s_max = std::max(j.blind_s_max, t_end - lost_since);
  if (!std::isfinite(j.min_fov_margin)) j.min_fov_margin = -1.0;
  j.success = flown && !crashed && j.blind_s_max <= kMaxBlindS;
  return j;
}

sim::Scenario courseFlight(const sim::Scenario& scenario) {
  const auto traj = scenario.trajectory();
  const auto* course = dynamic_cast<const model::GateCourseTrajectory*>(traj.get());
  if (course == nullptr) {
    throw params::ConfigError("gate-sequence: scenario '" + scenario.name +
                              "' is not a gate sequence (mission trajectory: gates)");
  }
  sim::Scenario s = scenario;
  s.duration_s = sim::Scenario::kArmingS + course->gateTime(course->numGates() - 1) + kAfterCourseS;
  return s;
}

namespace {

/// The second vehicle of each course: camera tilted up, faster reference.
constexpr double kFastUptiltDeg = 20.0;
constexpr double kFastSpeedMps = 10.0;
constexpr double kFastMarginMps2 = 4.0;

struct GateSequenceTrials {
  std::vector<runner::TrialConfig> configs;
  std::vector<std::string> labels;
  std::vector<int> course;             // index into courses
  std::vector<sim::Scenario> courses;  // each course once per vehicle
  std::vector<double> uptilt_deg;      // per entry of courses
  int trials = 20;
};

GateSequenceTrials gateSequenceTrials(const ExperimentOptions& opt) {
  GateSequenceTrials t;
  t.trials = opt.trials > 0 ? opt.trials : (opt.quick ? 1 : 20);
  for (const sim::Scenario& scenario : experimentScenarios(opt, gateSequenceCourses())) {
    // The scenario's own vehicle and mission; and the vehicle with its camera tilted up, which
    // keeps the tag above the opening in view while it pitches into a hard acceleration, at
    // kFastSpeedMps and kFastMarginMps2.
    t.courses.push_back(courseFlight(scenario));
    t.uptilt_deg.push_back(0.0);
    if (!opt.quick) {
      sim::Scenario fast = scenario;
      fast.mission.speed_mps = kFastSpeedMps;
      fast.mission.thrust_margin_m_s2 = kFastMarginMps2;
      fast.deriveFromMission();
      t.courses.push_back(courseFlight(fast));
      t.uptilt_deg.push_back(kFastUptiltDeg);
    }
  }
  for (std::size_t c = 0; c < t.courses.size(); ++c) {
    // The landmark-frame objective: a gate sequence's formulation (controller::bestFormulation).
    ExperimentOptions o = opt;
    if (t.uptilt_deg[c] != 0.0) o.stack = withCameraUptilt(o.stack, t.uptilt_deg[c]);
    const runner::Mission mission =
        runner::missionFor(t.courses[c], o.stack.controller.camera_mount);
    const std::string name = t.courses[c].name + (t.uptilt_deg[c] != 0.0 ? "_uptilt" : "");
    for (int k = 0; k < t.trials; ++k) {
      // The same draws for both vehicles of a course.
      runner::TrialConfig cfg = randomisedTrial(
          o, mission, 100.0 + static_cast<double>(c / (opt.quick ? 1 : 2)), true, k);
      cfg.controller_log = false;
      t.configs.push_back(cfg);
      t.labels.push_back(name + "_" + std::to_string(k));
      t.course.push_back(static_cast<int>(c));
    }
  }
  return t;
}

bool crashedOf(const runner::TrialOutcome& o) {
  const FlightSummary& s = o.summary;
  return s.sim_state == "failed" || s.reason.find("altitude below") != std::string::npos;
}

std::string vec3(const model::Vec3& v) {
  std::ostringstream o;
  o.precision(6);
  o << v.x() << " " << v.y() << " " << v.z();
  return o.str();
}

/// The gates' inner squares (closed polylines) and tag centres, for gnuplot.
void writeCourse(const std::string& path, const CourseWorld& c) {
  std::ostringstream o;
  for (const GateGeometry& g : c.gates) {
    const double h = 0.5 * g.inner_m;
    const model::Vec2 corners[5] = {{-h, -h}, {h, -h}, {h, h}, {-h, h}, {-h, -h}};
    for (const model::Vec2& k : corners) {
      o << vec3(g.p_w + g.q_wl * model::Vec3(k.x(), k.y(), 0.0)) << "\n";
    }
    o << "\n\n";
  }
  for (const model::Vec3& t : c.tags_w) o << vec3(t) << "\n";
  std::ofstream(path) << o.str();
}

void plotCourse(const OutputDirs& dirs, const GateSequenceTrials& t, int c,
                const std::vector<runner::TrialOutcome>& out, const model::CameraMount& mount,
                const CourseBound& bound) {
  const std::string name = t.courses[static_cast<std::size_t>(c)].name +
                           (t.uptilt_deg[static_cast<std::size_t>(c)] != 0.0 ? "_uptilt" : "");
  const CourseWorld course = courseWorld(t.courses[static_cast<std::size_t>(c)]);
  const std::string gates = dirs.datum(name + "_gates.dat");
  writeCourse(gates, course);
  const int n_gates = static_cast<int>(course.gates.size());
  std::string top, three_d;
  int drawn = 0;
  for (std::size_t i = 0; i < t.configs.size() && drawn < 10; ++i) {
    if (t.course[i] != c || !out[i].evaluator) continue;
    const std::string f = dirs.datum("track_" + t.labels[i] + ".dat");
    writeTrack(f, *out[i].evaluator, mount);
    top += std::string(top.empty() ? "" : ", ") + "'" + f + "' u 2:3 w l lw 1.5 lc " +
           std::to_string(drawn + 1) + " notitle";
    three_d += std::string(three_d.empty() ? "" : ", ") + "'" + f + "' u 2:3:4 w l lw 1.5 lc " +
               std::to_string(drawn + 1) + " notitle";
    ++drawn;
  }
  if (drawn == 0) return;
  // The point-mass bound's path.
  const std::string pm = dirs.datum(name + "_point_mass.dat");
  {
    std::ofstream f(pm);
    for (const model::Vec3& p : bound.p_w) f << vec3(p) << "\n";
  }
  const std::string gate_curves = "'" + gates + "' index 0:" + std::to_string(n_gates - 1) +
                                  " u 1:2 w l lw 4 lc rgb 'black' t 'gate openings', '" + gates +
                                  "' index " + std::to_string(n_gates) +
                                  " u 1:2 w p pt 7 ps 1.5 lc rgb 'red' t 'tags'";
  runGnuplot(
      dirs.datum(name + "_top.gp"),
      std::string(kGnuplotHead) + "set output '" + dirs.figure(name + "_top.png") +
          "'\nset title '" + name +
          ": flown paths (top view), point-mass bound dashed' noenhanced\nset xlabel 'x_W [m]'\n"
          "set ylabel 'y_W [m]'\nset size ratio -1\nplot " +
          top + ", '" + pm + "' u 1:2 w l dt 2 lw 2 lc rgb 'gray40' t 'point-mass bound', " +
          gate_curves + "\n");
  const std::string gates3 = "'" + gates + "' index 0:" + std::to_string(n_gates - 1) +
                             " u 1:2:3 w l lw 4 lc rgb 'black' t 'gate openings', '" + gates +
                             "' index " + std::to_string(n_gates) +
                             " u 1:2:3 w p pt 7 ps 1.5 lc rgb 'red' t 'tags'";
  runGnuplot(
      dirs.datum(name + "_3d.gp"),
      std::string(kGnuplotHead) + "set output '" + dirs.figure(name + "_3d.png") +
          "'\nset title '" + name +
          ": flown paths through the gates (3-D)' noenhanced\nset xlabel 'x_W [m]'\nset ylabel "
          "'y_W [m]'\nset zlabel 'z_W [m]'\nset view 60, 30\nset view equal xyz\nsplot " +
          three_d + ", " + gates3 + "\n");
}

int report(const ExperimentOptions& opt, const GateSequenceTrials& t, const CampaignResults& r) {
  const OutputDirs dirs = OutputDirs::of(opt);
  writeTrialsCsv(dirs.datum("trials.csv"), t.labels, r.outcomes);
  const ImageBounds image = ImageBounds::of(opt.stack.sim.camera, opt.stack.controller.ocp);
  std::vector<Row> rows;
  std::string notes;
  bool all_ok = true;
  std::ofstream per_trial(dirs.datum("sequence.csv"));
  per_trial << "label,success,crashed,gates_inside,crossings,course_time_s,blind_s_max,"
               "min_fov_margin,max_true_fov_violation,crossing_margins_m,reason\n";
  std::map<std::string, CourseBound> bounds;
  for (std::size_t c = 0; c < t.courses.size(); ++c) {
    const sim::Scenario& s = t.courses[c];
    const CourseWorld course = courseWorld(s);
    std::vector<model::Vec3> centres;
    for (const GateGeometry& g : course.gates) centres.push_back(g.p_w);
    CourseBoundOptions bo;
    bo.c_max_m_s2 = s.mission.reference_limits.thrust_max_m_s2;
    // One bound per course: both vehicles fly the same gates from the same start.
    const std::string key = s.name + "@" + num(bo.c_max_m_s2, 6);
    if (bounds.count(key) == 0) bounds[key] = pointMassCourseTime(s.initial.p_w, centres, bo);
    const CourseBound& bound = bounds[key];
    const std::string vehicle =
        t.uptilt_deg[c] != 0.0 ? "camera up " + num(t.uptilt_deg[c], 3) + "°" : "level camera";
    int trials = 0, ok = 0;
    double time_sum = 0, time_max = 0, min_margin = 1e9, blind_max = 0, fov_viol = 0;
    for (std::size_t i = 0; i < t.configs.size(); ++i) {
      if (t.course[i] != static_cast<int>(c) || !r.outcomes[i].evaluator) continue;
      ++trials;
      const SequenceJudgement jd =
          judgeSequence(t.configs[i].mission.scenario, r.outcomes[i].evaluator->track(),
                        t.configs[i].stack.sim.camera_mount, image, crashedOf(r.outcomes[i]),
                        opt.stack.estimator.handover_distance_m);
      per_trial << t.labels[i] << "," << jd.success << "," << jd.crashed << "," << jd.gates_inside
                << "," << jd.crossings.size() << "," << jd.course_time_s << "," << jd.blind_s_max
                << "," << jd.min_fov_margin << "," << jd.max_true_fov_violation << ",";
      for (const GateCrossing& g : jd.crossings) per_trial << g.margin_m << " ";
      per_trial << ",\"" << r.outcomes[i].summary.reason << "\"\n";
      blind_max = std::max(blind_max, jd.blind_s_max);
      min_margin = std::min(min_margin, jd.min_fov_margin);
      fov_viol = std::max(fov_viol, jd.max_true_fov_violation);
      if (!jd.success) continue;
      ++ok;
      time_sum += jd.course_time_s;
      time_max = std::max(time_max, jd.course_time_s);
    }
    const double rate = trials > 0 ? static_cast<double>(ok) / trials : 0.0;
    all_ok = all_ok && rate >= 0.95;
    const double mean_time = ok > 0 ? time_sum / ok : -1.0;
    rows.push_back(Row()
                       .set("course", s.name)
                       .set("vehicle", vehicle)
                       .set("speed_cap_mps", s.mission.speed_mps)
                       .set("thrust_margin_m_s2", s.mission.thrust_margin_m_s2)
                       .set("trials", trials)
                       .set("successes", ok)
                       .set("course_time_s", mean_time)
                       .set("course_time_max_s", ok > 0 ? time_max : -1.0)
                       .set("point_mass_bound_s", bound.time_s)
                       .set("bound_converged", bound.converged)
                       .set("min_fov_margin", min_margin)
                       .set("blind_s_max", blind_max)
                       .set("max_true_fov_violation", fov_viol));
    notes += s.name + " (" + vehicle + ", " + num(s.mission.speed_mps, 3) +
             " m/s cap): " + std::to_string(ok) + "/" + std::to_string(trials) +
             " courses flown; mean course time " + num(mean_time, 3) +
             " s against the point-mass bound " + num(bound.time_s, 3) + " s (" +
             std::to_string(static_cast<int>(bound.dt_s.size())) + " intervals, ‖a − g‖ ≤ " +
             num(bo.c_max_m_s2, 3) + " m/s² from rest through the gate centres). ";
    plotCourse(dirs, t, static_cast<int>(c), r.outcomes,
               model::tiltedUp(opt.stack.sim.camera_mount, t.uptilt_deg[c] * M_PI / 180.0), bound);
  }
  notes +=
      "Success: every gate crossed inside its opening in order (truth), no crash, the current "
      "target tag never out of the true view longer than " +
      num(kMaxBlindS, 2) +
      " s. course_time_s: mission start to the last gate's crossing, mean over the successes. "
      "min_fov_margin / max_true_fov_violation: the true image of the current target tag on the "
      "approaches (tag farther than the handover distance, " +
      num(opt.stack.estimator.handover_distance_m, 3) +
      " m): distance to the image edge and excess over the FOV constraint (the worst over all "
      "trials); nearer, in a gate's passage, the constraint is released where the reference "
      "itself loses the tag, and the tag leaves the image by design. The trials' progress line "
      "counts the flight evaluator's trajectory judgement, of the first tag only: it fails "
      "every course by design.";
  writeSummary(dirs.out, "gate-sequence", rows, r.wall_s,
               "Gate sequences: slalom and loop, randomised starts", notes, opt, r.jobs);
  return all_ok ? 0 : 1;
}

}  // namespace

Campaign gateSequenceCampaign(const ExperimentOptions& opt) {
  return campaignOfConfigs(
      gateSequenceTrials(opt),
      [opt](const GateSequenceTrials& t, const CampaignResults& r) { return report(opt, t, r); });
}

}  // namespace pcvpc::experiments
