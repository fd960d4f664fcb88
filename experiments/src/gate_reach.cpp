#include "pcvpc/experiments/gate_reach.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <sstream>

#include "pcvpc/evaluation/plots.hpp"
#include "pcvpc/experiments/outputs.hpp"
#include "pcvpc/experiments/parallel_trials.hpp"
#include "pcvpc/sim/renderer.hpp"

namespace pcvpc::experiments {

using evaluation::maxDefined;
using evaluation::meanFinite;
using evaluation::num;
using evaluation::orNan;
using evaluation::Row;
using evaluation::runGnuplot;

namespace {

constexpr int kStarts = 5;  // Table I

/// What to fly: `trials` flights from each start, start-major.
struct GateReachTrials {
  int trials = 1;
  int starts = kStarts;  ///< number of start scenarios (Table I: 5)
  std::vector<runner::TrialConfig> configs;
  std::vector<std::string> labels;
  const runner::TrialConfig& first(int start) const {
    return configs[static_cast<std::size_t>((start - 1) * trials)];
  }
};

GateReachTrials gateReachTrials(const ExperimentOptions& opt) {
  GateReachTrials t;
  t.trials = opt.trials > 0 ? opt.trials : 1;
  std::vector<std::string> table_i;
  for (int start = 1; start <= kStarts; ++start) {
    table_i.push_back("gate_reach_" + std::to_string(start));
  }
  const std::vector<sim::Scenario> starts = experimentScenarios(opt, table_i);
  t.starts = static_cast<int>(starts.size());
  for (std::size_t i = 0; i < starts.size(); ++i) {
    const int start = static_cast<int>(i) + 1;
    // Judged in the goal frame of the formulation flown (the same point for the paper's gate).
    const runner::StackParams stack = opt.stackFor(starts[i]);  // its vehicle, under --config
    const runner::Mission mission = runner::missionFor(starts[i], stack.controller);
    for (int k = 0; k < t.trials; ++k) {
      runner::TrialConfig c;
      c.stack = stack;
      c.mission = mission;
      if (opt.quick) c.mission.scenario.duration_s = 6.0;
      c.seed = opt.seed + static_cast<std::uint64_t>(k);
      t.configs.push_back(c);
      t.labels.push_back("start" + std::to_string(start));
    }
  }
  return t;
}

/// How it went: one row per start, and the totals the check and the notes use.
struct GateReachSummary {
  std::vector<Row> rows;
  int successes = 0;
  std::vector<double> speeds;  ///< average speed of every converged flight [m/s]
};

GateReachSummary summarise(const GateReachTrials& t, const std::vector<runner::TrialOutcome>& out) {
  GateReachSummary g;
  for (int start = 1; start <= t.starts; ++start) {
    int ok = 0;
    std::optional<double> beyond;
    std::vector<double> ttc, spd, fin;
    for (int k = 0; k < t.trials; ++k) {
      const auto& s = out[static_cast<std::size_t>((start - 1) * t.trials + k)].summary;
      ok += s.success;
      if (s.time_to_converge_s) ttc.push_back(*s.time_to_converge_s);
      if (s.average_speed_mps) {
        spd.push_back(*s.average_speed_mps);
        g.speeds.push_back(*s.average_speed_mps);
      }
      fin.push_back(orNan(s.final_position_error_m));
      beyond = maxDefined(beyond, s.max_true_fov_violation);
    }
    g.successes += ok;
    const auto& sc = t.first(start).mission.scenario;
    std::ostringstream pos;
    pos << "(" << sc.initial.p_w.x() << ", " << sc.initial.p_w.y() << ", " << sc.initial.p_w.z()
        << ")";
    g.rows.push_back(
        Row()
            .set("start", start)
            .set("position_m", pos.str())
            .set("heading_deg", std::round(model::yawOf(sc.initial.q_wb) * 180.0 / M_PI))
            .set("trials", t.trials)
            .set("successes", ok)
            .set("time_to_converge_s", meanFinite(ttc))
            .set("average_speed_mps", meanFinite(spd))
            .set("final_position_error_m", meanFinite(fin))
            .set("max_true_fov_violation", beyond));
  }
  return g;
}

/// paths.png: the first flight from each start, top view, with the gate and the goal.
void plotPaths(const OutputDirs& dirs, const GateReachTrials& t,
               const std::vector<runner::TrialOutcome>& out, const model::CameraMount& mount) {
  std::string plot = std::string(kGnuplotHead) + "set output '" + dirs.figure("paths.png") +
                     "'\nset title 'Gate reaching: paths (top view)'\n" +
                     "set xlabel 'x_W [m]'\nset ylabel 'y_W [m]'\nset size ratio -1\n" +
                     gateLine(t.configs[0].mission.scenario.landmark.p_w) + "plot ";
  for (int start = 1; start <= t.starts; ++start) {
    const auto& o = out[static_cast<std::size_t>((start - 1) * t.trials)];
    const std::string f = dirs.datum("track_start" + std::to_string(start) + ".dat");
    writeTrack(f, *o.evaluator, mount);
    plot += std::string(start > 1 ? ", " : "") + "'" + f + "' u 2:3 w l lw 2 t 'start " +
            std::to_string(start) + (o.summary.success ? "" : " (failed)") + "'";
  }
  const auto& g = t.configs[0].mission.eval.goal_p_w;
  plot += ", '-' u 1:2 w p pt 7 ps 2 lc rgb 'red' t 'goal'\n" + std::to_string(g.x()) + " " +
          std::to_string(g.y()) + "\ne\n";
  runGnuplot(dirs.datum("paths.gp"), plot);
}

/// reference_image.png (the camera at the goal) and initial_image_<start>.png: rendered frames.
void writeImages(const OutputDirs& dirs, const GateReachTrials& t, const ExperimentOptions& opt) {
  const auto& mount = opt.stack.controller.camera_mount;
  sim::SceneRenderer renderer(opt.stack.sim.camera, opt.stack.sim.render);
  for (int start = 0; start <= t.starts; ++start) {
    const auto& sc = t.first(std::max(1, start)).mission.scenario;
    const model::Vec3 p_wb = start == 0 ? t.configs[0].mission.eval.goal_p_w : sc.initial.p_w;
    const model::Quat q_wb = start == 0 ? model::Quat::Identity() : sc.initial.q_wb;
    model::Vec3 p_wc;
    model::Quat q_wc;
    sim::cameraPoseFromBody(p_wb, q_wb, mount, &p_wc, &q_wc);
    const image_t img = renderer.render(p_wc, q_wc, sc.landmark.p_w, sc.landmark.q_wl);
    cv::Mat m(img.height, img.width, CV_8UC1, const_cast<std::uint8_t*>(img.data.data()),
              static_cast<std::size_t>(img.stride));
    cv::imwrite(dirs.figure(start == 0 ? std::string("reference_image.png")
                                       : "initial_image_" + std::to_string(start) + ".png"),
                m);
  }
}

/// The report: trials.csv, the summary, the paths and the rendered frames.
int report(const ExperimentOptions& opt, const GateReachTrials& t, const CampaignResults& r) {
  const OutputDirs dirs = OutputDirs::of(opt);
  const auto& out = r.outcomes;
  writeTrialsCsv(dirs.datum("trials.csv"), t.labels, out);

  const GateReachSummary g = summarise(t, out);
  writeSummary(
      dirs.out, "gate-reach", g.rows, r.wall_s, "Gate reaching from the five Table I starts",
      "Average speed over all converged flights: " + num(meanFinite(g.speeds), 3) +
          " m/s (paper: 2.4 m/s). Success: tag detected in every frame, within 0.3 m and 0.3 m/s "
          "of the goal within 15 s (DESIGN §7).",
      opt, r.jobs);

  plotPaths(dirs, t, out, opt.stack.controller.camera_mount);
  writeImages(dirs, t, opt);
  return g.successes == t.starts * t.trials ? 0 : 1;
}

}  // namespace

Campaign gateReachCampaign(const ExperimentOptions& opt) {
  return campaignOfConfigs(
      gateReachTrials(opt),
      [opt](const GateReachTrials& t, const CampaignResults& r) { return report(opt, t, r); });
}

}  // namespace pcvpc::experiments
