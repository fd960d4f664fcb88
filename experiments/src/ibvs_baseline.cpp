#include "pcvpc/experiments/ibvs_baseline.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>

#include "pcvpc/controller/ibvs/ibvs_controller_node.hpp"
#include "pcvpc/evaluation/plots.hpp"
#include "pcvpc/experiments/outputs.hpp"
#include "pcvpc/experiments/parallel_trials.hpp"
#include "pcvpc/params/params.hpp"

namespace pcvpc::experiments {

using evaluation::Fields;
using evaluation::FlightEvaluator;
using evaluation::ImageBounds;
using evaluation::imageFrameGnuplot;
using evaluation::jsonString;
using evaluation::maxDefined;
using evaluation::meanFinite;
using evaluation::num;
using evaluation::orNan;
using evaluation::runGnuplot;
using evaluation::writeColumns;
using evaluation::writeMarkdownTable;

namespace {

using model::Vec3;

/// One (task, start or speed, controller) cell of the comparison.
struct Cell {
  std::string task;  // "gate_reach" | "quarter_circle"
  int start = 0;
  double speed = 0;
  std::string controller;  // "pcvpc" | "ibvs"
  std::size_t first = 0;   // index of its first trial in the config list
  bool isGate() const { return task == "gate_reach"; }
  std::string label() const {
    return task + "_" + (isGate() ? "start" + std::to_string(start) : "v" + num(speed)) + "_" +
           controller;
  }
  std::string trackFile() const {
    return "track_" + (isGate() ? "gate_start" + std::to_string(start) : "qc_v" + num(speed)) +
           "_" + controller + ".dat";
  }
};

// --- Trials: what to fly -------------------------------------------------------------------------

/// Gate reaching from some Table I starts and the quarter circle at some speeds, each with PCVPC
/// then IBVS, `trials` flights per cell.
struct IbvsTrials {
  int trials = 1;
  std::vector<int> starts;
  std::vector<double> speeds;  ///< [m/s]
  std::vector<runner::TrialConfig> configs;
  std::vector<Cell> cells;
  std::vector<std::string> labels;
};

IbvsTrials ibvsTrials(const ExperimentOptions& opt, const controller::IbvsParams& ibvs) {
  if (!opt.scenarios.empty()) {
    throw params::ConfigError(
        "--scenario: ibvs-baseline flies the Table I starts and the quarter circle, as the paper");
  }
  IbvsTrials t;
  t.trials = opt.trials > 0 ? opt.trials : 1;
  t.starts = opt.quick ? std::vector<int>{1, 3} : std::vector<int>{1, 2, 3, 4, 5};
  t.speeds = opt.speeds;
  if (t.speeds.empty())
    t.speeds = opt.quick ? std::vector<double>{4.0} : std::vector<double>{2, 4, 6, 8, 9};
  const runner::ControllerFactory ibvs_factory = [ibvs](const controller::ControllerParams& cp) {
    return std::make_unique<controller::IbvsControllerNode>(ibvs, cp);
  };
  auto add = [&](Cell c, const runner::Mission& mission) {
    c.first = t.configs.size();
    t.cells.push_back(c);
    for (int k = 0; k < t.trials; ++k) {
      runner::TrialConfig tc;
      tc.stack = opt.stackFor(mission.scenario);
      tc.mission = mission;
      tc.seed = opt.seed + static_cast<std::uint64_t>(k);
      if (c.controller == "ibvs") tc.controller_factory = ibvs_factory;
      t.configs.push_back(tc);
      t.labels.push_back(c.label());
    }
  };
  // Each scenario's goal seen through the camera mount it flies with.
  const auto mountOf = [&](const sim::Scenario& s) { return opt.stackFor(s).controller.camera_mount; };
  for (int s : t.starts) {
    const sim::Scenario gate = sim::loadScenario("gate_reach_" + std::to_string(s));
    runner::Mission m = runner::missionFor(gate, mountOf(gate));
    if (opt.quick) m.scenario.duration_s = 6.0;
    for (const char* ctrl : {"pcvpc", "ibvs"}) add(Cell{"gate_reach", s, 0.0, ctrl, 0}, m);
  }
  const sim::Scenario arc = sim::loadScenario("quarter_circle");
  for (double v : t.speeds) {
    const runner::Mission m = runner::missionFor(arc.atSpeed(v, 1), mountOf(arc));
    for (const char* ctrl : {"pcvpc", "ibvs"}) add(Cell{"quarter_circle", 0, v, ctrl, 0}, m);
  }
  return t;
}

/// trials.csv: every flight, with its controller.
void writeIbvsTrialsCsv(const std::string& path, const IbvsTrials& t,
                        const std::vector<runner::TrialOutcome>& out) {
  std::ofstream f(path);
  f << "trial,label,controller,success,reason,duration_s,time_to_converge_s,average_speed_mps,"
       "final_position_error_m,tracking_rmse_m,tracking_max_m,max_altitude_change_m,min_true_fov_"
       "margin,"
       "tag_lost_total_s,tag_lost_longest_s,frames,detections,failsafe_commands,sim_time_s,wall_"
       "time_s\n";
  for (std::size_t i = 0; i < out.size(); ++i) {
    const auto& s = out[i].summary;
    std::string reason = s.reason;
    std::replace(reason.begin(), reason.end(), ',', ';');
    std::replace(reason.begin(), reason.end(), '"', '\'');
    f << i << "," << t.labels[i] << "," << (t.configs[i].controller_factory ? "ibvs" : "pcvpc")
      << "," << (s.success ? 1 : 0) << ",\"" << reason << "\"," << s.duration_s << ","
      << csvCell(s.time_to_converge_s) << "," << csvCell(s.average_speed_mps) << ","
      << csvCell(s.final_position_error_m) << "," << csvCell(s.tracking_rmse_m) << ","
      << csvCell(s.tracking_max_m) << "," << csvCell(s.max_altitude_change_m) << ","
      << csvCell(s.min_true_fov_margin) << "," << csvCell(s.tag_lost_total_s) << ","
      << csvCell(s.tag_lost_longest_s) << "," << s.frames << "," << s.detections << ","
      << s.failsafe_commands << "," << out[i].sim_time_s << "," << out[i].wall_time_s << "\n";
  }
}

// --- Summary: how each controller did ------------------------------------------------------------

/// The row of one cell (means over its trials); `successes` gets the successful flights.
Fields cellRow(const Cell& c, int trials, const std::vector<runner::TrialOutcome>& out,
               int* successes) {
  int ok = 0;
  std::string first_failure;
  std::vector<double> ttc, spd, fin, rmse, tmax, dz, margin, lost;
  std::optional<double> beyond;
  for (int k = 0; k < trials; ++k) {
    const auto& s = out[c.first + static_cast<std::size_t>(k)].summary;
    ok += s.success ? 1 : 0;
    if (!s.success && first_failure.empty()) first_failure = s.reason;
    ttc.push_back(orNan(s.time_to_converge_s));
    spd.push_back(orNan(s.average_speed_mps));
    fin.push_back(orNan(s.final_position_error_m));
    rmse.push_back(orNan(s.tracking_rmse_m));
    tmax.push_back(orNan(s.tracking_max_m));
    dz.push_back(orNan(s.max_altitude_change_m));
    margin.push_back(orNan(s.min_true_fov_margin));
    lost.push_back(orNan(s.tag_lost_longest_s));
    beyond = maxDefined(beyond, s.max_true_fov_violation);
  }
  *successes = ok;
  Fields r;
  r.emplace_back("task", jsonString(c.task));
  if (c.isGate()) {
    r.emplace_back("start", std::to_string(c.start));
  } else {
    r.emplace_back("speed_mps", num(c.speed));
  }
  r.emplace_back("controller", jsonString(c.controller));
  r.emplace_back("trials", std::to_string(trials));
  r.emplace_back("successes", std::to_string(ok));
  if (c.isGate()) {
    r.emplace_back("time_to_converge_s", num(meanFinite(ttc)));
    r.emplace_back("average_speed_mps", num(meanFinite(spd)));
    r.emplace_back("final_position_error_m", num(meanFinite(fin)));
  } else {
    r.emplace_back("tracking_rmse_m", num(meanFinite(rmse)));
    r.emplace_back("tracking_max_m", num(meanFinite(tmax)));
    r.emplace_back("max_altitude_change_m", num(meanFinite(dz)));
  }
  r.emplace_back("min_fov_margin", num(meanFinite(margin)));
  r.emplace_back("tag_lost_longest_s", num(meanFinite(lost)));
  r.emplace_back("max_true_fov_violation", num(beyond));
  r.emplace_back("failure", jsonString(first_failure));
  return r;
}

struct IbvsSummary {
  std::vector<Fields> gate_rows, qc_rows;
  bool pcvpc_all_ok = true;                           ///< the check
  int ok_by_ctrl[2] = {0, 0}, n_by_ctrl[2] = {0, 0};  ///< [pcvpc, ibvs] flights
};

IbvsSummary summarise(const IbvsTrials& t, const std::vector<runner::TrialOutcome>& out) {
  IbvsSummary s;
  for (const Cell& c : t.cells) {
    int ok = 0;
    Fields r = cellRow(c, t.trials, out, &ok);
    const int ci = c.controller == "ibvs" ? 1 : 0;
    s.ok_by_ctrl[ci] += ok;
    s.n_by_ctrl[ci] += t.trials;
    if (ci == 0 && ok < t.trials) s.pcvpc_all_ok = false;
    (c.isGate() ? s.gate_rows : s.qc_rows).push_back(std::move(r));
  }
  return s;
}

/// summary.json: the IBVS gains and both tables' rows (gate reaching first).
void writeIbvsSummaryJson(const std::string& path, const IbvsSummary& s,
                          const controller::IbvsParams& ibvs, double wall, int jobs,
                          const ExperimentOptions& opt) {
  std::ofstream j(path);
  j << "{\"experiment\": \"ibvs-baseline\", \"wall_time_s\": " << num(wall)
    << ", \"jobs\": " << jobs << ", \"seed\": " << opt.seed
    << ", \"quick\": " << (opt.quick ? "true" : "false") << ", \"ibvs\": {"
    << "\"lambda_per_s\": " << ibvs.lambda_per_s << ", \"lambda_d_per_s\": " << ibvs.lambda_d_per_s
    << ", \"max_feedback_speed_mps\": " << ibvs.max_feedback_speed_mps
    << ", \"k_v_per_s\": " << ibvs.k_v_per_s << ", \"rate_hz\": " << ibvs.rate_hz
    << ", \"feedforward\": " << (ibvs.feedforward ? "true" : "false") << "}, \"rows\": [";
  bool first = true;
  for (const auto* rows : {&s.gate_rows, &s.qc_rows}) {
    for (const auto& r : *rows) {
      j << (first ? "\n  " : ",\n  ") << "{";
      first = false;
      for (std::size_t k = 0; k < r.size(); ++k)
        j << (k ? ", " : "") << "\"" << r[k].first << "\": " << r[k].second;
      j << "}";
    }
  }
  j << "\n]}\n";
}

void writeIbvsSummaryMd(const std::string& path, const IbvsSummary& s,
                        const controller::IbvsParams& ibvs, double wall, int jobs,
                        const ExperimentOptions& opt) {
  std::ofstream m(path);
  m << "# PCVPC vs a classical IBVS baseline\n\n";
  m << "IBVS: one point feature (tag centre) in the rotation-free virtual camera, v = -λ L_v⁺ (s "
       "- s*) + "
       "λ_d (d - d*) n with Z = d·n_z (λ = "
    << ibvs.lambda_per_s << " 1/s, λ_d = " << ibvs.lambda_d_per_s << " 1/s, feedback speed ≤ "
    << ibvs.max_feedback_speed_mps
    << " m/s), plus the reference velocity/acceleration/heading rate as feedforward "
       "on trajectories; a velocity loop (k_v = "
    << ibvs.k_v_per_s
    << " 1/s) gives thrust direction and collective thrust, body rates from the attitude error, "
       "heading facing the landmark. Same estimator, same estimate-only interface, same thrust "
       "and rate bounds "
       "as PCVPC; no field-of-view constraint and no prediction.\n\n";
  m << "## Gate reaching (Table I starts)\n\n";
  writeMarkdownTable(m, s.gate_rows);
  m << "\n";
  m << "## Quarter circle\n\n";
  writeMarkdownTable(m, s.qc_rows);
  m << "\n";
  m << "Totals: PCVPC " << s.ok_by_ctrl[0] << "/" << s.n_by_ctrl[0] << ", IBVS " << s.ok_by_ctrl[1]
    << "/" << s.n_by_ctrl[1]
    << " flights succeeded (success criteria of DESIGN §7). min_fov_margin: smallest distance of "
       "the true "
       "feature to the image edge in normalised coordinates (negative: it left the image).\n\n";
  m << "Wall time " << num(wall) << " s on " << jobs << " parallel jobs (seed " << opt.seed
    << ").\n";
}

// --- Figures ------------------------------------------------------------------------------------

/// Track columns: t x y z s_x s_y d yaw_deg ref_x ref_y ref_z tracking_error speed.
void writeComparisonTrack(const std::string& path, const FlightEvaluator& e) {
  std::vector<std::vector<double>> rows;
  for (const auto& p : e.track()) {
    rows.push_back({p.t_s, p.p_w.x(), p.p_w.y(), p.p_w.z(), p.s_x, p.s_y, p.d,
                    p.yaw_rad * 180.0 / M_PI, p.has_ref ? p.p_ref_w.x() : NAN,
                    p.has_ref ? p.p_ref_w.y() : NAN, p.has_ref ? p.p_ref_w.z() : NAN,
                    p.tracking_error_m, p.v_w.norm()});
  }
  writeColumns(
      path,
      "t_s x_m y_m z_m s_x s_y d_m yaw_deg ref_x_m ref_y_m ref_z_m tracking_error_m speed_mps",
      rows);
}

/// One line per gate-reaching cell: `columns` of its track, dashed for IBVS, a colour per start.
std::string gateCurves(const OutputDirs& dirs, const IbvsTrials& t,
                       const std::vector<runner::TrialOutcome>& out, const char* columns,
                       bool mark_failed) {
  std::ostringstream p;
  bool first = true;
  for (const Cell& c : t.cells) {
    if (!c.isGate()) continue;
    const bool ok = out[c.first].summary.success;
    p << (first ? "" : ", ") << "'" << dirs.datum(c.trackFile()) << "' u " << columns
      << " w l lw 2 " << (c.controller == "ibvs" ? "dt 2 " : "") << "lc " << c.start << " t '"
      << c.controller << " start " << c.start << (mark_failed && !ok ? " (failed)" : "") << "'";
    first = false;
  }
  return p.str();
}

/// gate_paths.png (top view with the goal) and gate_image.png (feature tracks in the image).
void plotGate(const OutputDirs& dirs, const IbvsTrials& t,
              const std::vector<runner::TrialOutcome>& out, const ImageBounds& image) {
  const Vec3 landmark = t.configs.front().mission.scenario.landmark.p_w;
  const Vec3 g = t.configs.front().mission.eval.goal_p_w;
  std::ostringstream p;
  p << kGnuplotHead << "set output '" << dirs.figure("gate_paths.png") << "'\n"
    << "set title 'Gate reaching: PCVPC (solid) vs IBVS (dashed), top view'\nset xlabel 'x_W "
       "[m]'\n"
    << "set ylabel 'y_W [m]'\nset size ratio -1\nset key outside right\n"
    << gateLine(landmark) << "plot " << gateCurves(dirs, t, out, "2:3", true)
    << ", '-' u 1:2 w p pt 7 ps 2 lc rgb 'red' t 'goal'\n"
    << g.x() << " " << g.y() << "\ne\n";
  runGnuplot(dirs.datum("gate_paths.gp"), p.str());
  std::ostringstream im;
  im << kGnuplotHead << "set output '" << dirs.figure("gate_image.png") << "'\n"
     << "set title 'Gate reaching: true feature track in the real image, PCVPC (solid) vs IBVS "
        "(dashed)'\n"
     << imageFrameGnuplot(image) << "set key outside right\nplot "
     << gateCurves(dirs, t, out, "5:6", false) << "\n";
  runGnuplot(dirs.datum("gate_image.gp"), im.str());
}

/// qc_v<speed>_paths.png, _image.png and _altitude.png: PCVPC and IBVS at one speed.
void plotQuarterCircle(const OutputDirs& dirs, const IbvsTrials& t,
                       const std::vector<runner::TrialOutcome>& out, const ImageBounds& image,
                       double v) {
  const Vec3 landmark = t.configs.front().mission.scenario.landmark.p_w;
  const std::string vt = "qc_v" + num(v);
  std::string ok_p = "?", ok_i = "?";
  for (const Cell& c : t.cells) {
    if (!c.isGate() && c.speed == v)
      (c.controller == "ibvs" ? ok_i : ok_p) = out[c.first].summary.success ? "ok" : "failed";
  }
  const std::string pcvpc = dirs.datum("track_" + vt + "_pcvpc.dat");
  const std::string ibvs = dirs.datum("track_" + vt + "_ibvs.dat");
  auto both = [&](const char* cols) {
    return "'" + pcvpc + "' u " + cols + " w l lw 2 lc rgb 'blue' t 'PCVPC', '" + ibvs + "' u " +
           cols + " w l lw 2 lc rgb 'red' t 'IBVS'\n";
  };
  runGnuplot(dirs.datum(vt + "_paths.gp"),
             std::string(kGnuplotHead) + "set output '" + dirs.figure(vt + "_paths.png") +
                 "'\nset title 'Quarter circle at " + num(v) + " m/s: PCVPC (" + ok_p +
                 ") vs IBVS (" + ok_i +
                 "), top view'\nset xlabel 'x_W [m]'\nset ylabel 'y_W [m]'\nset size ratio -1\n" +
                 gateLine(landmark) + "plot '" + pcvpc +
                 "' u 9:10 w l dt 3 lw 1.5 lc rgb 'gray40' t 'reference', " + both("2:3"));
  runGnuplot(dirs.datum(vt + "_image.gp"), std::string(kGnuplotHead) + "set output '" +
                                               dirs.figure(vt + "_image.png") +
                                               "'\nset title 'Quarter circle at " + num(v) +
                                               " m/s: true feature track in the real image'\n" +
                                               imageFrameGnuplot(image) + "plot " + both("5:6"));
  runGnuplot(dirs.datum(vt + "_altitude.gp"),
             std::string(kGnuplotHead) + "set output '" + dirs.figure(vt + "_altitude.png") +
                 "'\nset title 'Quarter circle at " + num(v) +
                 " m/s: altitude'\nset xlabel 'time [s]'\nset ylabel 'z_W [m]'\nplot " +
                 both("1:4"));
}

/// The report: trials.csv, both tables and the figures (first trial of each cell).
int report(const ExperimentOptions& opt, const controller::IbvsParams& ibvs, const IbvsTrials& t,
           const CampaignResults& r) {
  const OutputDirs dirs = OutputDirs::of(opt);
  const auto& out = r.outcomes;
  writeIbvsTrialsCsv(dirs.datum("trials.csv"), t, out);

  const IbvsSummary s = summarise(t, out);
  writeIbvsSummaryJson(dirs.figure("summary.json"), s, ibvs, r.wall_s, r.jobs, opt);
  writeIbvsSummaryMd(dirs.figure("summary.md"), s, ibvs, r.wall_s, r.jobs, opt);

  for (const Cell& c : t.cells)
    writeComparisonTrack(dirs.datum(c.trackFile()), *out[c.first].evaluator);
  const ImageBounds image = ImageBounds::of(opt.stack.sim.camera, opt.stack.controller.ocp);
  plotGate(dirs, t, out, image);
  for (double v : t.speeds) plotQuarterCircle(dirs, t, out, image, v);
  return s.pcvpc_all_ok ? 0 : 1;
}

}  // namespace

Campaign ibvsBaselineCampaign(const ExperimentOptions& opt) {
  const controller::IbvsParams ibvs;
  return campaignOfConfigs(ibvsTrials(opt, ibvs),
                           [opt, ibvs](const IbvsTrials& t, const CampaignResults& r) {
                             return report(opt, ibvs, t, r);
                           });
}

}  // namespace pcvpc::experiments
