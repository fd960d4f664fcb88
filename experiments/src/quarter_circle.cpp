#include "pcvpc/experiments/quarter_circle.hpp"

#include <algorithm>
#include <memory>
#include <optional>

#include "pcvpc/evaluation/plots.hpp"
#include "pcvpc/experiments/outputs.hpp"
#include "pcvpc/experiments/parallel_trials.hpp"

namespace pcvpc::experiments {

using evaluation::ImageBounds;
using evaluation::maxDefined;
using evaluation::meanFinite;
using evaluation::num;
using evaluation::orNan;
using evaluation::Row;
using evaluation::runGnuplot;

namespace {

/// What to fly: `trials` flights at each speed, speed-major.
struct QuarterCircleTrials {
  std::vector<double> speeds;  ///< [m/s]
  int trials = 1;
  std::vector<runner::TrialConfig> configs;
  std::vector<std::string> labels;
  std::size_t first(std::size_t speed_index) const {
    return speed_index * static_cast<std::size_t>(trials);
  }
};

QuarterCircleTrials quarterCircleTrials(const ExperimentOptions& opt) {
  QuarterCircleTrials t;
  t.speeds = opt.speeds;
  if (t.speeds.empty())
    t.speeds = opt.quick ? std::vector<double>{1.0, 9.0}
                         : std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  t.trials = opt.trials > 0 ? opt.trials : 1;
  const sim::Scenario arc = sweptScenario(opt, "quarter_circle");
  for (double v : t.speeds) {
    const runner::Mission mission =
        runner::missionFor(arc.atSpeed(v, 1), opt.stackFor(arc).controller.camera_mount);
    for (int k = 0; k < t.trials; ++k) {
      runner::TrialConfig c;
      c.stack = opt.stackFor(arc);
      c.mission = mission;
      c.seed = opt.seed + static_cast<std::uint64_t>(k);
      t.configs.push_back(c);
      t.labels.push_back("v" + num(v));
    }
  }
  return t;
}

/// One row per speed; `ok_up_to_9` is the check (every flight up to 9 m/s succeeded, the paper).
std::vector<Row> summarise(const QuarterCircleTrials& t,
                           const std::vector<runner::TrialOutcome>& out, bool* ok_up_to_9) {
  std::vector<Row> rows;
  *ok_up_to_9 = true;
  for (std::size_t i = 0; i < t.speeds.size(); ++i) {
    int ok = 0;
    std::optional<double> beyond;
    std::vector<double> rmse, dz, margin, lost;
    for (int k = 0; k < t.trials; ++k) {
      const auto& s = out[t.first(i) + static_cast<std::size_t>(k)].summary;
      ok += s.success;
      rmse.push_back(orNan(s.tracking_rmse_m));
      dz.push_back(orNan(s.max_altitude_change_m));
      margin.push_back(orNan(s.min_true_fov_margin));
      lost.push_back(orNan(s.tag_lost_longest_s));
      beyond = maxDefined(beyond, s.max_true_fov_violation);
    }
    if (t.speeds[i] <= 9.0 && ok < t.trials) *ok_up_to_9 = false;
    rows.push_back(Row()
                       .set("speed_mps", t.speeds[i])
                       .set("trials", t.trials)
                       .set("successes", ok)
                       .set("tracking_rmse_m", meanFinite(rmse))
                       .set("max_altitude_change_m", meanFinite(dz))
                       .set("min_fov_margin", meanFinite(margin))
                       .set("tag_lost_longest_s", meanFinite(lost))
                       .set("max_true_fov_violation", beyond));
  }
  return rows;
}

/// path_v<speed>.png (path with camera axes) of one flight; writes its track and arrows.
void plotPath(const OutputDirs& dirs, const std::string& tag, double speed,
              const runner::TrialOutcome& o, const model::Vec3& landmark,
              const model::CameraMount& mount) {
  const std::string track = dirs.datum("track_" + tag + ".dat");
  const std::string axes = dirs.datum("axes_" + tag + ".dat");
  writeTrack(track, *o.evaluator, mount);
  writeArrows(axes, *o.evaluator, mount, 20);
  runGnuplot(dirs.datum("path_" + tag + ".gp"),
             std::string(kGnuplotHead) + "set output '" + dirs.figure("path_" + tag + ".png") +
                 "'\nset title 'Quarter circle at " + num(speed) +
                 " m/s: path and camera axes (blue z_c, red x_c)'\nset xlabel 'x_W [m]'\n"
                 "set ylabel 'y_W [m]'\nset size ratio -1\nset xrange [-3:7]\nset yrange [-7:7]\n" +
                 gateLine(landmark) + "plot '" + track +
                 "' u 12:13 w l dt 2 lc rgb 'gray40' t 'reference', '" + track +
                 "' u 2:3 w l lw 2 lc rgb 'black' t 'flown', '" + axes +
                 "' u 1:2:3:4 w vectors lc rgb 'blue' t 'z_c', '' u 1:2:5:6 w vectors lc rgb "
                 "'red' t 'x_c'\n");
}

/// path figures at 1 and 9 m/s (or every speed of a list of at most two) and altitude.png.
void plotFigures(const OutputDirs& dirs, const QuarterCircleTrials& t,
                 const std::vector<runner::TrialOutcome>& out, const model::CameraMount& mount) {
  std::string alt = std::string(kGnuplotHead) + "set output '" + dirs.figure("altitude.png") +
                    "'\nset title 'Quarter circle: altitude'\n"
                    "set xlabel 'time [s]'\nset ylabel 'z_W [m]'\nplot ";
  int n = 0;
  for (std::size_t i = 0; i < t.speeds.size(); ++i) {
    const double v = t.speeds[i];
    if (!(v == 1.0 || v == 9.0 || t.speeds.size() <= 2)) continue;
    const std::string tag = "v" + num(v);
    plotPath(dirs, tag, v, out[t.first(i)], t.configs[t.first(i)].mission.scenario.landmark.p_w,
             mount);
    alt += std::string(n++ ? ", " : "") + "'" + dirs.datum("track_" + tag + ".dat") +
           "' u 1:4 w l lw 2 t '" + num(v) + " m/s'";
  }
  alt += "\n";
  runGnuplot(dirs.datum("altitude.gp"), alt);
}

/// The report: trials.csv, the summary and the figures.
int report(const ExperimentOptions& opt, const QuarterCircleTrials& t, const CampaignResults& r) {
  const OutputDirs dirs = OutputDirs::of(opt);
  const auto& out = r.outcomes;
  writeTrialsCsv(dirs.datum("trials.csv"), t.labels, out);

  bool ok_up_to_9 = true;
  const std::vector<Row> rows = summarise(t, out, &ok_up_to_9);
  const ImageBounds image = ImageBounds::of(opt.stack.sim.camera, opt.stack.controller.ocp);
  writeSummary(
      dirs.out, "quarter-circle", rows, r.wall_s,
      "Quarter circle (r = 8 m about the landmark, ±45°)",
      "Paper: succeeds up to 9 m/s; max altitude change 1.072 m at 9 m/s. min_fov_margin is the "
      "smallest distance of the true feature to the image edge in normalised coordinates (edge at "
      "|s_x| = " +
          num(image.edge_max.x(), 3) + ", |s_y| = " + num(image.edge_max.y(), 3) + ").",
      opt, r.jobs);

  plotFigures(dirs, t, out, opt.stack.controller.camera_mount);
  return ok_up_to_9 ? 0 : 1;
}

}  // namespace

Campaign quarterCircleCampaign(const ExperimentOptions& opt) {
  return campaignOfConfigs(
      quarterCircleTrials(opt),
      [opt](const QuarterCircleTrials& t, const CampaignResults& r) { return report(opt, t, r); });
}

}  // namespace pcvpc::experiments
