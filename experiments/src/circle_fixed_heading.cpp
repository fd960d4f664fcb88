#include "pcvpc/experiments/circle_fixed_heading.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

#include "pcvpc/evaluation/plots.hpp"
#include "pcvpc/experiments/outputs.hpp"
#include "pcvpc/experiments/parallel_trials.hpp"

namespace pcvpc::experiments {

using evaluation::FlightEvaluator;
using evaluation::imageFrameGnuplot;
using evaluation::Row;
using evaluation::runGnuplot;

namespace {

/// What to fly: one circle at --speeds[0] (default 2 m/s) with heading reference 0.
runner::TrialConfig circleTrial(const ExperimentOptions& opt, double v) {
  runner::TrialConfig c;
  const sim::Scenario circle = sweptScenario(opt, "circle_fixed_heading");
  c.stack = opt.stackFor(circle);
  c.mission = runner::missionFor(circle.atSpeed(v, 1), c.stack.controller.camera_mount);
  c.seed = opt.seed;
  return c;
}

/// The single row: success, the largest heading the controller chose, tracking and FOV margin.
Row summarise(double v, const runner::TrialOutcome& o) {
  double max_yaw = 0;
  for (const auto& p : o.evaluator->track()) max_yaw = std::max(max_yaw, std::abs(p.yaw_rad));
  const auto& s = o.summary;
  return Row()
      .set("speed_mps", v)
      .set("trials", 1)
      .set("successes", s.success ? 1 : 0)
      .set("max_heading_deg", max_yaw * 180.0 / M_PI)
      .set("tracking_rmse_m", s.tracking_rmse_m)
      .set("min_fov_margin", s.min_true_fov_margin)
      .set("max_true_fov_violation", s.max_true_fov_violation);
}

/// heading.png, path.png (with camera axes) and image.png (feature track in the image).
void plotFigures(const OutputDirs& dirs, const FlightEvaluator& e,
                 const model::CameraMount& mount) {
  const std::string track = dirs.datum("track.dat"), axes = dirs.datum("axes.dat");
  writeTrack(track, e, mount);
  writeArrows(axes, e, mount, 25);
  runGnuplot(dirs.datum("heading.gp"),
             std::string(kGnuplotHead) + "set output '" + dirs.figure("heading.png") +
                 "'\n"
                 "set title 'Circle with heading reference 0: heading the controller chose'\n"
                 "set xlabel 'time [s]'\nset ylabel 'heading [deg]'\n"
                 "plot '" +
                 track + "' u 1:8 w l lw 2 t 'flown heading', 0 dt 2 t 'reference'\n");
  runGnuplot(dirs.datum("path.gp"),
             std::string(kGnuplotHead) + "set output '" + dirs.figure("path.png") +
                 "'\nset title 'Circle: path and camera axes'\n"
                 "set xlabel 'x_W [m]'\nset ylabel 'y_W [m]'\nset size ratio -1\n" +
                 gateLine(model::Vec3(6, 0, 3)) + "plot '" + track +
                 "' u 12:13 w l dt 2 t 'reference', '' u 2:3 w l lw 2 t 'flown', '" + axes +
                 "' u 1:2:3:4 w vectors lc rgb 'blue' t 'z_c'\n");
  runGnuplot(dirs.datum("image.gp"),
             std::string(kGnuplotHead) + "set output '" + dirs.figure("image.png") +
                 "'\nset title 'Feature track in the image'\n" + imageFrameGnuplot(e.spec().image) +
                 "set cblabel 'time [s]'\nplot '" + track +
                 "' u 5:6:1 w p pt 7 ps 0.4 lc palette notitle\n");
}

/// The report: trials.csv, the summary row and the figures.
int report(const ExperimentOptions& opt, double v, const CampaignResults& r) {
  const OutputDirs dirs = OutputDirs::of(opt);
  const auto& out = r.outcomes;
  writeTrialsCsv(dirs.datum("trials.csv"), {"circle"}, out);
  writeSummary(
      dirs.out, "circle-fixed-heading", {summarise(v, out[0])}, r.wall_s,
      "Circle with a fixed heading reference (Fig. 5)",
      "Reference heading 0 throughout; the controller turns towards the gate to keep it in view.",
      opt, r.jobs);
  plotFigures(dirs, *out[0].evaluator, opt.stack.controller.camera_mount);
  return out[0].summary.success ? 0 : 1;
}

}  // namespace

Campaign circleFixedHeadingCampaign(const ExperimentOptions& opt) {
  const double v = opt.speeds.empty() ? 2.0 : opt.speeds.front();
  const auto config = std::make_shared<const runner::TrialConfig>(circleTrial(opt, v));
  Campaign c;
  c.size = 1;
  c.trial = [config](std::size_t) { return *config; };
  c.report = [opt, v](const CampaignResults& r) { return report(opt, v, r); };
  return c;
}

}  // namespace pcvpc::experiments
