#include "pcvpc/experiments/gate_any_pose.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "pcvpc/evaluation/plots.hpp"
#include "pcvpc/evaluation/verdict.hpp"
#include "pcvpc/experiments/outputs.hpp"
#include "pcvpc/experiments/parallel_trials.hpp"

namespace pcvpc::experiments {

using evaluation::num;
using evaluation::Row;
using evaluation::runGnuplot;
using evaluation::TrackPoint;

namespace {

constexpr double kDeg = M_PI / 180.0;

double wrapPi(double a) { return std::atan2(std::sin(a), std::cos(a)); }

/// Heading of a body facing the tag along its normal (z_L into the tag) [rad].
double gateNormalYaw(const model::Quat& q_wl) {
  const model::Vec3 z = q_wl.normalized() * model::Vec3::UnitZ();
  return std::atan2(z.y(), z.x());
}

}  // namespace

const std::vector<double>& gateYawsDeg() {
  static const std::vector<double> k = {0.0, 15.0, -15.0, 30.0, -30.0, 45.0, -45.0};
  return k;
}

sim::Scenario yawedGate(const sim::Scenario& table_i, double gate_yaw_rad) {
  sim::Scenario s = table_i;
  const model::Quat r(Eigen::AngleAxisd(gate_yaw_rad, model::Vec3::UnitZ()));
  s.landmark.q_wl = (r * table_i.landmark.q_wl).normalized();
  s.initial.p_w = table_i.landmark.p_w + r * (table_i.initial.p_w - table_i.landmark.p_w);
  s.initial.v_w = r * table_i.initial.v_w;
  s.initial.q_wb = (r * table_i.initial.q_wb).normalized();
  s.mission.gate_yaw_rad = wrapPi(table_i.mission.gate_yaw_rad + gate_yaw_rad);
  std::ostringstream name;
  name << table_i.name << "_gate" << std::lround(gate_yaw_rad / kDeg);
  s.name = name.str();
  return s;
}

runner::TrialConfig gatePoseTrial(const runner::StackParams& base, const sim::Scenario& scenario,
                                  bool landmark_objective, std::uint64_t seed) {
  runner::TrialConfig c;
  c.stack = base;
  c.stack.controller.ocp.landmark_orientation_objective = landmark_objective;
  c.mission =
      runner::missionFor(scenario, base.controller.camera_mount, runner::GoalFrame::kLandmark);
  c.seed = seed;
  c.controller_log = false;
  return c;
}

GateHold judgeGateHold(const std::vector<TrackPoint>& track, const model::Vec3& goal_p_w,
                       double goal_yaw_rad, double converge_time_limit_s, bool flight_success) {
  GateHold h;
  if (track.empty()) return h;
  const double t_end = track.back().t_s;
  double last_outside = -1.0;  // last time the error was ≥ the tolerance
  for (const TrackPoint& p : track) {
    const double e = (p.p_w - goal_p_w).norm();
    if (!(e < kHoldPositionM)) last_outside = p.t_s;
    if (p.t_s >= t_end - kHoldWindowS) {
      h.max_error_last_m = std::max(h.max_error_last_m, e);
      h.max_yaw_error_last_deg =
          std::max(h.max_yaw_error_last_deg, std::abs(wrapPi(p.yaw_rad - goal_yaw_rad)) / kDeg);
    }
  }
  h.final_error_m = (track.back().p_w - goal_p_w).norm();
  const bool converged = last_outside < t_end;
  if (converged) h.time_to_converge_s = std::max(0.0, last_outside);
  h.success = flight_success && converged && *h.time_to_converge_s <= converge_time_limit_s &&
              h.max_error_last_m < kHoldPositionM && h.max_yaw_error_last_deg <= kHoldYawDeg;
  return h;
}

GateHold judgeGateHold(const runner::TrialConfig& config, const runner::TrialOutcome& outcome) {
  const auto& eval = config.mission.eval;
  return judgeGateHold(outcome.evaluator->track(), eval.goal_p_w,
                       gateNormalYaw(config.mission.scenario.landmark.q_wl),
                       eval.converge_time_limit_s, outcome.summary.success);
}

namespace {

struct GateAnyPoseTrials {
  std::vector<runner::TrialConfig> configs;
  std::vector<std::string> labels;
  struct Cell {
    double gate_yaw_deg;
    int start;
    bool landmark;
  };
  std::vector<Cell> cells;
};

GateAnyPoseTrials gateAnyPoseTrials(const ExperimentOptions& opt) {
  GateAnyPoseTrials t;
  std::vector<std::string> table_i;
  for (int start = 1; start <= 5; ++start) table_i.push_back("gate_reach_" + std::to_string(start));
  const std::vector<sim::Scenario> starts = experimentScenarios(opt, table_i);
  const std::vector<double> yaws = opt.quick ? std::vector<double>{30.0} : gateYawsDeg();
  for (const bool landmark : {true, false}) {
    for (const double yaw : yaws) {
      for (std::size_t i = 0; i < starts.size(); ++i) {
        const sim::Scenario s = yawedGate(starts[i], yaw * kDeg);
        t.configs.push_back(gatePoseTrial(opt.stackFor(s), s, landmark, opt.seed));
        t.labels.push_back(std::string(landmark ? "landmark_" : "paper_") + s.name);
        t.cells.push_back({yaw, static_cast<int>(i) + 1, landmark});
      }
    }
  }
  return t;
}

/// paths_gate30.png: top view of the flights to the gate yawed 30°, both formulations.
void plotPaths(const OutputDirs& dirs, const GateAnyPoseTrials& t,
               const std::vector<runner::TrialOutcome>& out, const model::CameraMount& mount) {
  std::string plot = std::string(kGnuplotHead) + "set output '" + dirs.figure("paths_gate30.png") +
                     "'\nset title 'Gate yawed 30°: paper (dashed) vs landmark frame (solid), "
                     "top view'\nset xlabel 'x_W [m]'\nset ylabel 'y_W [m]'\nset size ratio -1\n";
  std::string curves;
  bool have_goal = false;
  model::Vec3 goal = model::Vec3::Zero(), p_l = goal;
  model::Quat q_wl = model::Quat::Identity();
  for (std::size_t i = 0; i < t.cells.size(); ++i) {
    if (t.cells[i].gate_yaw_deg != 30.0) continue;
    const std::string f = dirs.datum("track_" + t.labels[i] + ".dat");
    writeTrack(f, *out[i].evaluator, mount);
    curves += std::string(curves.empty() ? "" : ", ") + "'" + f + "' u 2:3 w l lw 2 dt " +
              (t.cells[i].landmark ? "1" : "2") + " lc " + std::to_string(t.cells[i].start) +
              " t '" + (t.cells[i].landmark ? "ours" : "paper") + " start " +
              std::to_string(t.cells[i].start) + "'";
    goal = t.configs[i].mission.eval.goal_p_w;
    p_l = t.configs[i].mission.scenario.landmark.p_w;
    q_wl = t.configs[i].mission.scenario.landmark.q_wl;
    have_goal = true;
  }
  if (!have_goal) return;
  // The gate as a segment through its centre along x_L (horizontal, in its plane).
  const model::Vec3 x_l = q_wl * model::Vec3::UnitX();
  const model::Vec3 a = p_l - x_l, b = p_l + x_l;
  plot += "set key outside right\nplot " + curves +
          ", '-' u 1:2 w l lw 4 lc rgb 'black' t 'gate', '-' u 1:2 w p pt 7 ps 2 lc rgb 'red' t "
          "'goal on the normal'\n" +
          std::to_string(a.x()) + " " + std::to_string(a.y()) + "\n" + std::to_string(b.x()) + " " +
          std::to_string(b.y()) + "\ne\n" + std::to_string(goal.x()) + " " +
          std::to_string(goal.y()) + "\ne\n";
  runGnuplot(dirs.datum("paths_gate30.gp"), plot);
}

int report(const ExperimentOptions& opt, const GateAnyPoseTrials& t, const CampaignResults& r) {
  const OutputDirs dirs = OutputDirs::of(opt);
  writeTrialsCsv(dirs.datum("trials.csv"), t.labels, r.outcomes);
  std::vector<Row> rows;
  int ours = 0, ours_ok = 0, paper_yawed = 0, paper_yawed_ok = 0;
  double worst_err = 0, worst_yaw = 0;
  std::optional<double> worst_ttc, paper_min_yawed_err;
  int ours_unconverged = 0;
  for (std::size_t i = 0; i < t.cells.size(); ++i) {
    const auto& c = t.cells[i];
    const GateHold h = judgeGateHold(t.configs[i], r.outcomes[i]);
    rows.push_back(Row()
                       .set("gate_yaw_deg", c.gate_yaw_deg)
                       .set("start", c.start)
                       .set("formulation", std::string(c.landmark ? "landmark" : "paper"))
                       .set("success", h.success ? 1 : 0)
                       .set("time_to_converge_s", h.time_to_converge_s)
                       .set("max_error_last_3s_m", h.max_error_last_m)
                       .set("max_yaw_error_last_3s_deg", h.max_yaw_error_last_deg)
                       .set("final_error_m", h.final_error_m));
    if (c.landmark) {
      ++ours;
      ours_ok += h.success;
      worst_err = std::max(worst_err, h.max_error_last_m);
      worst_yaw = std::max(worst_yaw, h.max_yaw_error_last_deg);
      worst_ttc = evaluation::maxDefined(worst_ttc, h.time_to_converge_s);
      ours_unconverged += h.time_to_converge_s ? 0 : 1;
    } else if (c.gate_yaw_deg != 0.0) {
      ++paper_yawed;
      paper_yawed_ok += h.success;
      paper_min_yawed_err = evaluation::minDefined(paper_min_yawed_err, h.final_error_m);
    }
  }
  writeSummary(
      dirs.out, "gate-any-pose", rows, r.wall_s,
      "Gates at any pose: gate yaw × Table I start × formulation",
      "Landmark-frame objective: " + std::to_string(ours_ok) + "/" + std::to_string(ours) +
          " succeed; over them the largest error over the last " + "3 s is " + num(worst_err, 3) +
          " m, the largest yaw error " + num(worst_yaw, 3) +
          "°, the latest convergence (< 0.10 m from then on) " + evaluation::text(worst_ttc) +
          " s" +
          (ours_unconverged > 0 ? " (" + std::to_string(ours_unconverged) + " never converged)"
                                : std::string()) +
          ". The paper's formulation with the matching reference " +
          "heading: " + std::to_string(paper_yawed_ok) + "/" + std::to_string(paper_yawed) +
          " of the yawed gates succeed, final error ≥ " + evaluation::text(paper_min_yawed_err) +
          " m. Goal: d* = 2 m along the gate normal; " +
          "success: within 0.10 m and 2° of it over the last 3 s, converged within " +
          "15 s, tag detected in every frame.",
      opt, r.jobs);
  plotPaths(dirs, t, r.outcomes, opt.stack.controller.camera_mount);
  return ours_ok == ours ? 0 : 1;
}

}  // namespace

Campaign gateAnyPoseCampaign(const ExperimentOptions& opt) {
  return campaignOfConfigs(
      gateAnyPoseTrials(opt),
      [opt](const GateAnyPoseTrials& t, const CampaignResults& r) { return report(opt, t, r); });
}

}  // namespace pcvpc::experiments
