#include "pcvpc/experiments/success_rate.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <random>

#include "pcvpc/evaluation/plots.hpp"
#include "pcvpc/experiments/outputs.hpp"
#include "pcvpc/experiments/parallel_trials.hpp"

namespace pcvpc::experiments {

using evaluation::imageFrameGnuplot;
using evaluation::num;
using evaluation::Row;
using evaluation::RowTally;
using evaluation::runGnuplot;
using evaluation::writeColumns;

namespace {

/// Table II of the paper: speed [m/s] → (without, with) perception objective [%].
const std::map<double, std::pair<int, int>> kPaperPercent = {
    {6, {100, 100}}, {7, {100, 100}}, {8, {80, 100}}, {9, {0, 85}}, {10, {0, 0}}};

/// What to fly: for each speed, `trials` randomised flights with then without the perception
/// objective (in that order).
struct SuccessRateTrials {
  std::vector<double> speeds;  ///< [m/s]
  int trials = 20;
  int passes = 3;
  std::vector<runner::TrialConfig> configs;
  std::vector<std::string> labels;
};

}  // namespace

runner::TrialConfig randomisedTrial(const ExperimentOptions& opt, const runner::Mission& mission,
                                    double v, bool perception, int k) {
  runner::TrialConfig c;
  c.stack = opt.stackFor(mission.scenario);  // the scenario's vehicle, under --config
  c.stack.controller.ocp.perception_objective = perception;
  c.mission = mission;
  const std::uint64_t seed = opt.seed + static_cast<std::uint64_t>(k) * 7919u +
                             static_cast<std::uint64_t>(std::llround(v * 100));
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto& init = c.mission.scenario.initial;
  init.p_w += model::Vec3(0.15 * n01(rng), 0.15 * n01(rng), 0.1 * n01(rng));
  init.q_wb =
      model::fromEulerZyx(0.0, 0.0, model::yawOf(init.q_wb) + 3.0 * M_PI / 180.0 * n01(rng));
  c.stack.lockstep.latency.perception_us = static_cast<std::int64_t>(5000 + 10000 * u01(rng));
  c.stack.lockstep.latency.controller_us = static_cast<std::int64_t>(2000 + 6000 * u01(rng));
  c.seed = seed;
  return c;
}

namespace {

SuccessRateTrials successRateTrials(const ExperimentOptions& opt) {
  SuccessRateTrials t;
  t.speeds = opt.speeds;
  if (t.speeds.empty())
    t.speeds = opt.quick ? std::vector<double>{8.0} : std::vector<double>{6, 7, 8, 9, 10};
  t.trials = opt.trials > 0 ? opt.trials : 20;
  t.passes = opt.quick ? 1 : 3;
  const sim::Scenario arc = sweptScenario(opt, "quarter_circle");
  for (double v : t.speeds) {
    const runner::Mission mission =
        runner::missionFor(arc.atSpeed(v, t.passes), opt.stackFor(arc).controller.camera_mount);
    for (int perception = 1; perception >= 0; --perception) {
      for (int k = 0; k < t.trials; ++k) {
        t.configs.push_back(randomisedTrial(opt, mission, v, perception == 1, k));
        t.labels.push_back("v" + num(v) + (perception ? "_with" : "_without"));
      }
    }
  }
  return t;
}

/// One (speed, objective) cell: its first trial and its successes.
struct Cell {
  double speed = 0;
  bool perception = true;
  std::size_t first = 0;
  int successes = 0;
  std::string tag() const { return "v" + num(speed) + (perception ? "_with" : "_without"); }
};

/// One row per cell; `beats` is the check: every row, with and without the objective, at least
/// the paper's rate.
std::vector<Row> summarise(const SuccessRateTrials& t, const std::vector<runner::TrialOutcome>& out,
                           std::vector<Cell>* cells, bool* beats) {
  std::vector<Row> rows;
  *beats = true;
  std::size_t idx = 0;
  for (double v : t.speeds) {
    for (int perception = 1; perception >= 0; --perception) {
      Cell c{v, perception == 1, idx, 0};
      RowTally tally;
      for (int k = 0; k < t.trials; ++k) {
        tally.add(out[idx + static_cast<std::size_t>(k)].summary);
      }
      c.successes = tally.successes;
      const auto it = kPaperPercent.find(v);
      const int paper_rate =
          it == kPaperPercent.end() ? -1 : (perception ? it->second.second : it->second.first);
      const double rate = 100.0 * c.successes / t.trials;
      if (paper_rate >= 0 && rate < paper_rate) *beats = false;
      rows.push_back(
          Row()
              .set("speed_mps", v)
              .set("perception", perception == 1)
              .set("trials", t.trials)
              .set("successes", c.successes)
              .set("success_rate_percent", rate)
              .raw("paper_percent", paper_rate >= 0 ? std::to_string(paper_rate) : "null")
              .set("max_true_fov_violation", tally.max_true_fov_violation)
              .set("max_true_fov_violation_successful", tally.max_true_fov_violation_successful));
      cells->push_back(c);
      idx += static_cast<std::size_t>(t.trials);
    }
  }
  return rows;
}

/// features_<cell>.png: the image-space feature distribution of every trial of a cell.
void plotFeatures(const OutputDirs& dirs, const SuccessRateTrials& t, const Cell& c,
                  const std::vector<runner::TrialOutcome>& out) {
  std::vector<std::vector<double>> feat;
  for (int k = 0; k < t.trials; ++k) {
    for (const auto& f : out[c.first + static_cast<std::size_t>(k)].evaluator->features())
      feat.push_back({f.s_x, f.s_y, f.d});
  }
  const std::string data = dirs.datum("features_" + c.tag() + ".dat");
  writeColumns(data, "s_x s_y d_m", feat);
  runGnuplot(dirs.datum("features_" + c.tag() + ".gp"),
             std::string(kGnuplotHead) + "set output '" +
                 dirs.figure("features_" + c.tag() + ".png") +
                 "'\nset title 'Feature in the image, " + num(c.speed) + " m/s, " +
                 (c.perception ? "with" : "without") + " perception objective (" +
                 std::to_string(c.successes) + "/" + std::to_string(t.trials) + " succeeded)'\n" +
                 imageFrameGnuplot(out[c.first].evaluator->spec().image) +
                 "set cblabel 'distance [m]'\nset palette rgb 33,13,10\n"
                 "plot '" +
                 data + "' u 1:2:3 w p pt 7 ps 0.3 lc palette notitle\n");
}

std::string notes(int passes) {
  return "A trial is " + std::to_string(passes) +
         " consecutive passes of the quarter circle with a randomised start (σ 0.15 m, 3° yaw), "
         "sensor noise seed and latencies (perception 5–15 ms, controller 2–8 ms). It fails if "
         "the "
         "tag is lost for more than 0.2 s or leaves the image, the tracking error exceeds 1.5 m, "
         "the "
         "vehicle drops below 0.3 m, or the controller fails (DESIGN §7). paper_percent: Table "
         "II.";
}

/// The report: trials.csv, the rows, the feature figures and the summary.
int report(const ExperimentOptions& opt, const SuccessRateTrials& t, const CampaignResults& r) {
  const OutputDirs dirs = OutputDirs::of(opt);
  const auto& out = r.outcomes;
  writeTrialsCsv(dirs.datum("trials.csv"), t.labels, out);

  std::vector<Cell> cells;
  bool beats = true;
  const std::vector<Row> rows = summarise(t, out, &cells, &beats);
  for (const Cell& c : cells) plotFeatures(dirs, t, c, out);
  writeSummary(dirs.out, "success-rate", rows, r.wall_s,
               "Success rate with and without the perception objective (Table II)", notes(t.passes),
               opt, r.jobs);
  return beats ? 0 : 1;
}

}  // namespace

Campaign successRateCampaign(const ExperimentOptions& opt) {
  return campaignOfConfigs(
      successRateTrials(opt),
      [opt](const SuccessRateTrials& t, const CampaignResults& r) { return report(opt, t, r); });
}

}  // namespace pcvpc::experiments
