#include "pcvpc/experiments/gate_sequence.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include "pcvpc/evaluation/gate_course.hpp"
#include "pcvpc/evaluation/plots.hpp"
#include "pcvpc/evaluation/verdict.hpp"
#include "pcvpc/experiments/course_bound.hpp"
#include "pcvpc/experiments/fastest_arc.hpp"
#include "pcvpc/experiments/outputs.hpp"
#include "pcvpc/experiments/parallel_trials.hpp"
#include "pcvpc/experiments/success_rate.hpp"
#include "pcvpc/model/gate_course.hpp"
#include "pcvpc/params/params.hpp"

namespace pcvpc::experiments {

using evaluation::CourseWorld;
using evaluation::courseWorld;
using evaluation::FlightSummary;
using evaluation::GateCrossing;
using evaluation::GateGeometry;
using evaluation::num;
using evaluation::Row;
using evaluation::runGnuplot;

const std::vector<std::string>& gateSequenceCourses() {
  static const std::vector<std::string> k = {"slalom_3_gates", "loop_4_gates"};
  return k;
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
      t.courses.push_back(courseFlight(withCameraUptilt(opt, fast, kFastUptiltDeg)));
      t.uptilt_deg.push_back(kFastUptiltDeg);
    }
  }
  for (std::size_t c = 0; c < t.courses.size(); ++c) {
    // The landmark-frame objective: a gate sequence's formulation (controller::bestFormulation).
    // Each course flies its scenario's vehicle (randomisedTrial: opt.stackFor).
    const runner::Mission mission =
        runner::missionFor(t.courses[c], opt.stackFor(t.courses[c]).controller.camera_mount);
    const std::string name = t.courses[c].name + (t.uptilt_deg[c] != 0.0 ? "_uptilt" : "");
    for (int k = 0; k < t.trials; ++k) {
      // The same draws for both vehicles of a course.
      runner::TrialConfig cfg = randomisedTrial(
          opt, mission, 100.0 + static_cast<double>(c / (opt.quick ? 1 : 2)), true, k);
      cfg.controller_log = false;
      t.configs.push_back(cfg);
      t.labels.push_back(name + "_" + std::to_string(k));
      t.course.push_back(static_cast<int>(c));
    }
  }
  return t;
}

/// A failure the sim reports or the altitude bound broken (the verdict's reason says which).
bool crashedOf(const FlightSummary& s) {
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
  std::vector<Row> rows;
  std::string notes;
  bool all_ok = true;
  std::ofstream per_trial(dirs.datum("sequence.csv"));
  per_trial << "label,success,crashed,gates_inside,crossings,course_time_s,blind_s_max,"
               "min_fov_margin,max_true_fov_violation,crossing_margins_m,verdict\n";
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
    double time_sum = 0;
    std::optional<double> time_max, min_margin, blind_max, fov_viol;
    for (std::size_t i = 0; i < t.configs.size(); ++i) {
      if (t.course[i] != static_cast<int>(c) || !r.outcomes[i].evaluator) continue;
      ++trials;
      // The flight evaluator's verdict of the course, as the progress line counted it.
      const FlightSummary& f = r.outcomes[i].summary;
      per_trial << t.labels[i] << "," << f.success << "," << crashedOf(f) << "," << f.gates_inside
                << "," << f.crossings.size() << "," << num(f.course_time_s, 6) << ","
                << num(f.blind_s_max, 6) << "," << num(f.min_true_fov_margin, 6) << ","
                << num(f.max_true_fov_violation, 6) << ",";
      for (const GateCrossing& g : f.crossings) per_trial << g.margin_m << " ";
      std::string verdict = evaluation::verdictLine(f);
      std::replace(verdict.begin(), verdict.end(), '"', '\'');
      per_trial << ",\"" << verdict << "\"\n";
      blind_max = evaluation::maxDefined(blind_max, f.blind_s_max);
      min_margin = evaluation::minDefined(min_margin, f.min_true_fov_margin);
      fov_viol = evaluation::maxDefined(fov_viol, f.max_true_fov_violation);
      if (!f.success) continue;
      ++ok;
      time_sum += f.course_time_s.value_or(0.0);  // defined for every course flown
      time_max = evaluation::maxDefined(time_max, f.course_time_s);
    }
    const double rate = trials > 0 ? static_cast<double>(ok) / trials : 0.0;
    all_ok = all_ok && rate >= 0.95;
    const std::optional<double> mean_time =
        ok > 0 ? std::optional<double>(time_sum / ok) : std::nullopt;
    rows.push_back(Row()
                       .set("course", s.name)
                       .set("vehicle", vehicle)
                       .set("speed_cap_mps", s.mission.speed_mps)
                       .set("thrust_margin_m_s2", s.mission.thrust_margin_m_s2)
                       .set("trials", trials)
                       .set("successes", ok)
                       .set("course_time_s", mean_time)
                       .set("course_time_max_s", time_max)
                       .set("point_mass_bound_s", bound.time_s)
                       .set("bound_converged", bound.converged)
                       .set("min_fov_margin", min_margin)
                       .set("blind_s_max", blind_max)
                       .set("max_true_fov_violation", fov_viol));
    notes += s.name + " (" + vehicle + ", " + num(s.mission.speed_mps, 3) +
             " m/s cap): " + std::to_string(ok) + "/" + std::to_string(trials) +
             " courses flown; mean course time " + evaluation::text(mean_time) +
             " s against the point-mass bound " + num(bound.time_s, 3) + " s (" +
             std::to_string(static_cast<int>(bound.dt_s.size())) + " intervals, ‖a − g‖ ≤ " +
             num(bo.c_max_m_s2, 3) + " m/s² from rest through the gate centres). ";
    plotCourse(dirs, t, static_cast<int>(c), r.outcomes, opt.stackFor(t.courses[c]).sim.camera_mount,
               bound);
  }
  notes +=
      "Success: every gate crossed inside its opening in order (truth), no crash, the current "
      "target tag never out of the true view longer than " +
      num(evaluation::EvaluationSpec().max_blind_s, 2) +
      " s (the flight evaluator's gate-course verdict, docs/evaluation.md; the trials' progress "
      "line counts the same). course_time_s: mission start to the last gate's crossing, mean over "
      "the successes. "
      "min_fov_margin / max_true_fov_violation: the true image of the current target tag on the "
      "approaches (tag farther than the handover distance, " +
      num(opt.stack.estimator.handover_distance_m, 3) +
      " m): distance to the image edge and excess over the FOV constraint (the worst over all "
      "trials); nearer, in a gate's passage, the constraint is released where the reference "
      "itself loses the tag, and the tag leaves the image by design. n/a: no course flown (course "
      "times) or the tag never seen on an approach (margins).";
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
