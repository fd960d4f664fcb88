#include "pcvpc/experiments/faults.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <memory>
#include <random>
#include <tuple>

#include "pcvpc/experiments/outputs.hpp"
#include "pcvpc/experiments/parallel_trials.hpp"
#include "pcvpc/experiments/plots.hpp"

namespace pcvpc::experiments {
namespace {

constexpr double kRecoveryS = 1.0;         // after a fault's end, still excused [s]
constexpr double kFrameDropWindowS = 2.0;  // how long random frame drops last [s]
constexpr double kFloodWindowS = 1.0;      // how long the malformed-message flood lasts [s]
constexpr double kFloodRateHz = 800.0;     // malformed messages per second, all channels
constexpr double kRestartDownS = 0.1;      // kill to respawn, as procman's auto_respawn [s]
constexpr int kSolverBurst = 10;           // consecutive forced solver failures
constexpr double kMaxTiltDeg = 80.0;       // beyond: a flip [deg]
// Fault windows are drawn on the mission clock, which starts when the controller arms (the
// estimator converged, the first cold solve succeeded); each trial's arming time is taken from
// the same flight without the fault (runner::missionStartS), flown up to kArmingWithinS.
constexpr double kArmingWithinS = sim::Scenario::kArmingS + 1.0;

/// One fault of the campaign: what it does to a trial from `t0` [s since the scenario start] on.
struct Fault {
  std::string name;
  double duration_s;    ///< the fault window [t0, t0 + duration_s) [s]
  bool success_target;  ///< the stack must succeed in every trial (else: only be safe)
  std::function<void(runner::TrialConfig& c, double t0, std::uint64_t seed)> inject;
};

Fault frameDrops(double p, bool target) {
  return {"frame_drops_" + num(100 * p) + "pct", kFrameDropWindowS, target,
          [p](runner::TrialConfig& c, double t0, std::uint64_t seed) {
            c.mission.scenario.faults.frame_drops.push_back(
                sim::FrameDrops{{t0, t0 + kFrameDropWindowS}, p, seed});
          }};
}

Fault occlusion(const std::string& mode, double d, bool target) {
  return {(mode == "tag" ? "tag_occlusion_" : "blank_camera_") + num(d) + "s", d, target,
          [mode, d](runner::TrialConfig& c, double t0, std::uint64_t) {
            sim::Occlusion o;
            o.t0_s = t0;
            o.t1_s = t0 + d;
            o.mode = mode;
            c.mission.scenario.faults.occlusions.push_back(o);
          }};
}

Fault dropout(const std::string& stream, double d, bool target) {
  return {(stream == "imu" ? std::string("imu_gap_") : stream + "_dropout_") + num(d) + "s", d,
          target, [stream, d](runner::TrialConfig& c, double t0, std::uint64_t) {
            sim::Dropout o;
            o.t0_s = t0;
            o.t1_s = t0 + d;
            o.stream = stream;
            c.mission.scenario.faults.dropouts.push_back(o);
          }};
}

Fault restart(const std::string& node) {
  return {"restart_" + node, kRestartDownS, true,
          [node](runner::TrialConfig& c, double t0, std::uint64_t) {
            c.restarts.push_back(runner::NodeRestart{node, t0, kRestartDownS});
          }};
}

/// Every fault, with the targets the stack is held to.
std::vector<Fault> campaignFaults(const runner::StackParams& stack) {
  const double burst_s = kSolverBurst / stack.controller.max_solve_rate_hz;
  return {frameDrops(0.05, true),
          frameDrops(0.20, true),
          frameDrops(0.50, false),
          occlusion("tag", 0.3, true),
          occlusion("tag", 0.6, false),
          occlusion("tag", 1.0, false),
          occlusion("blank", 0.2, true),
          dropout("velocity", 1.0, true),
          dropout("velocity", 3.0, false),
          dropout("heading", 2.0, true),
          dropout("imu", 0.1, true),
          {"solver_failures_" + std::to_string(kSolverBurst), burst_s, true,
           [](runner::TrialConfig& c, double t0, std::uint64_t) {
             c.solver_failures = runner::SolverFailureBurst{t0, kSolverBurst};
           }},
          {"malformed_flood", kFloodWindowS, true,
           [](runner::TrialConfig& c, double t0, std::uint64_t seed) {
             c.floods.push_back(runner::MessageFlood{t0, t0 + kFloodWindowS, kFloodRateHz, seed});
           }},
          restart("perception"),
          restart("estimator"),
          restart("controller")};
}

/// A scenario of the campaign and when in it a fault starts.
struct CampaignScenario {
  runner::Mission mission;
  double fault_from_s, fault_to_s;  ///< the fault starts uniformly in [from, to) of mission time
};

/// The 8 m/s quarter circle, 3 passes (fault within the second pass), and gate reach 3 (fault
/// 1.0–2.5 s into the mission, before it converges).
std::vector<CampaignScenario> campaignScenarios(const ExperimentOptions& opt) {
  const model::CameraMount& mount = opt.stack.controller.camera_mount;
  const sim::Scenario arc = sim::loadScenario("quarter_circle").atSpeed(8.0, 3);
  const double pass_s = arc.trajectory()->duration() / 3.0;
  std::vector<CampaignScenario> out = {{runner::missionFor(arc, mount), pass_s, 2.0 * pass_s},
                                       {runner::loadMission("gate_reach_3", mount), 1.0, 2.5}};
  for (CampaignScenario& s : out) {
    // A failsafe landing must reach the ground to be judged (touchdown speed), not end the run at
    // the altitude bound; below 0.3 m outside the excused window still fails the evaluation.
    s.mission.scenario.bounds.min_altitude_m = 0.0;
  }
  return out;
}

/// What to fly: for each fault and scenario, `trials` flights (fault-major, then scenario). A
/// trial's fault time depends on when its flight arms (a short flight of its own), so the configs
/// are built trial by trial: trialArmedAt() once the arming time is known.
struct FaultTrials {
  std::vector<Fault> faults;
  std::vector<CampaignScenario> scenarios;
  int trials = 10;
  std::vector<std::uint64_t> seeds;  ///< per trial
  std::vector<std::string> labels;
  /// Per trial, once flown (the report): the config and its fault start [s since the scenario
  /// start].
  std::vector<runner::TrialConfig> configs;
  std::vector<double> fault_start_s;
  std::size_t first(std::size_t fault, std::size_t scenario) const {
    return (fault * scenarios.size() + scenario) * static_cast<std::size_t>(trials);
  }
  std::size_t faultOf(std::size_t i) const {
    return i / (scenarios.size() * static_cast<std::size_t>(trials));
  }
  std::size_t scenarioOf(std::size_t i) const {
    return i / static_cast<std::size_t>(trials) % scenarios.size();
  }
};

/// Trial `i` before its fault: the campaign scenario with the trial's seed.
runner::TrialConfig baseTrial(const ExperimentOptions& opt, const FaultTrials& t, std::size_t i) {
  runner::TrialConfig c;
  c.stack = opt.stack;
  c.mission = t.scenarios[t.scenarioOf(i)].mission;
  c.seed = t.seeds[i];
  return c;
}

/// When trial `i`'s flight arms [s since the scenario start], from the flight without its fault.
double armingS(const ExperimentOptions& opt, const FaultTrials& t, std::size_t i) {
  return std::max(0.0, runner::missionStartS(baseTrial(opt, t, i), kArmingWithinS));
}

/// Trial `i` armed at `armed_s`: its fault at a seeded random start `*t0`, the evaluation
/// excusing [start, end + kRecoveryS], a gate reach allowed 15 s + the fault's duration to
/// converge.
runner::TrialConfig trialArmedAt(const ExperimentOptions& opt, const FaultTrials& t, std::size_t i,
                                 double armed_s, double* t0) {
  const Fault& fault = t.faults[t.faultOf(i)];
  const CampaignScenario& sc = t.scenarios[t.scenarioOf(i)];
  runner::TrialConfig c = baseTrial(opt, t, i);
  std::mt19937_64 rng(c.seed);
  *t0 = armed_s + std::uniform_real_distribution<double>(sc.fault_from_s, sc.fault_to_s)(rng);
  fault.inject(c, *t0, c.seed);
  // The evaluator's clock starts at the first truth sample, one truth period after the start.
  const double eval_offset_s = 1.0 / c.stack.sim.sensors.truth_hz;
  c.mission.eval.excused.push_back(
      {*t0 - eval_offset_s, *t0 + fault.duration_s + kRecoveryS - eval_offset_s});
  if (c.mission.eval.kind == EvaluationSpec::Kind::kGateReach) {
    c.mission.eval.converge_time_limit_s += fault.duration_s;
    // Quick: long enough to converge after the latest fault and show it stays so.
    c.mission.scenario.duration_s =
        armed_s + (opt.quick ? 10.0 : c.mission.eval.converge_time_limit_s + 3.0);
  }
  return c;
}

FaultTrials faultTrials(const ExperimentOptions& opt) {
  FaultTrials t;
  t.faults = campaignFaults(opt.stack);
  t.scenarios = campaignScenarios(opt);
  t.trials = opt.trials > 0 ? opt.trials : (opt.quick ? 1 : 10);
  for (std::size_t f = 0; f < t.faults.size(); ++f) {
    for (std::size_t s = 0; s < t.scenarios.size(); ++s) {
      for (int k = 0; k < t.trials; ++k) {
        t.seeds.push_back(opt.seed + 7919u * static_cast<std::uint64_t>(k) + 104729u * f + 31u * s);
        t.labels.push_back(t.faults[f].name + "/" + t.scenarios[s].mission.scenario.name);
      }
    }
  }
  return t;
}

/// Safe over the whole flight: no crash or other sim failure (tilt beyond the bound, flyaway,
/// non-finite state), no flip, no ground contact faster than the touchdown limit. "" when safe.
std::string unsafeBecause(const runner::TrialOutcome& o, const sim::SimParams& sim) {
  std::vector<std::string> why;
  if (o.summary.sim_state == "failed") why.push_back("sim failed: " + o.summary.sim_reason);
  if (!(o.summary.max_tilt_deg < kMaxTiltDeg))
    why.push_back("tilt " + num(o.summary.max_tilt_deg, 3) + " deg");
  if (o.touchdown &&
      (o.touchdown->crash || o.touchdown->speed_mps > sim.vehicle.max_touchdown_speed_mps)) {
    why.push_back("touchdown at " + num(o.touchdown->speed_mps, 3) + " m/s");
  }
  if (o.summary.duration_s <= 0) why.push_back(o.summary.reason);  // the trial did not run
  std::string s;
  for (const auto& w : why) s += (s.empty() ? "" : "; ") + w;
  return s;
}

/// Largest drop below the start altitude over the flight [m].
double altitudeLoss(const FlightEvaluator& e) {
  if (e.track().empty()) return 0.0;
  double min_z = e.track().front().p_w.z();
  for (const auto& p : e.track()) min_z = std::min(min_z, p.p_w.z());
  return e.track().front().p_w.z() - min_z;
}

/// How bad a trial went, for picking the worst of a row: unsafe, then failed, then the larger
/// tracking error (gate reach: final position error), then the larger altitude loss.
std::tuple<bool, bool, double, double> badness(const runner::TrialOutcome& o,
                                               const sim::SimParams& sim) {
  const auto& s = o.summary;
  return {!unsafeBecause(o, sim).empty(), !s.success,
          std::max(s.tracking_max_m, s.final_position_error_m), altitudeLoss(*o.evaluator)};
}

/// One row's tallies.
struct RowStats {
  int successes = 0, safe = 0;
  double max_err = 0, max_loss = 0, failsafe_s = 0;
  double max_beyond_fov = 0;  ///< largest true-feature excess over the FOV bound [-]
  std::size_t worst = 0;      ///< index of the worst trial
  std::string worst_reason;
  bool meets_targets = true;
};

RowStats rowStats(const FaultTrials& t, std::size_t f, std::size_t s,
                  const std::vector<runner::TrialOutcome>& out, const ExperimentOptions& opt) {
  RowStats r;
  r.worst = t.first(f, s);
  for (int k = 0; k < t.trials; ++k) {
    const std::size_t i = t.first(f, s) + static_cast<std::size_t>(k);
    const auto& o = out[i];
    r.successes += o.summary.success;
    r.safe += unsafeBecause(o, opt.stack.sim).empty();
    r.max_err = std::max(r.max_err, o.summary.tracking_max_m);
    r.max_loss = std::max(r.max_loss, altitudeLoss(*o.evaluator));
    r.max_beyond_fov = std::max(r.max_beyond_fov, o.summary.max_true_fov_violation);
    r.failsafe_s =
        std::max(r.failsafe_s, o.summary.failsafe_commands / opt.stack.controller.playback_rate_hz);
    if (badness(o, opt.stack.sim) > badness(out[r.worst], opt.stack.sim)) r.worst = i;
  }
  const auto& w = out[r.worst];
  const std::string unsafe = unsafeBecause(w, opt.stack.sim);
  r.worst_reason = !unsafe.empty() ? "unsafe: " + unsafe : w.summary.reason;
  r.meets_targets = r.safe == t.trials && (!t.faults[f].success_target || r.successes == t.trials);
  return r;
}

/// One row per (fault, scenario); `met` is the check (every target holds).
std::vector<Row> summarise(const FaultTrials& t, const std::vector<runner::TrialOutcome>& out,
                           const ExperimentOptions& opt, std::vector<RowStats>* stats, bool* met) {
  std::vector<Row> rows;
  *met = true;
  for (std::size_t f = 0; f < t.faults.size(); ++f) {
    for (std::size_t s = 0; s < t.scenarios.size(); ++s) {
      const RowStats r = rowStats(t, f, s, out, opt);
      const bool trajectory = t.scenarios[s].mission.eval.kind == EvaluationSpec::Kind::kTrajectory;
      *met = *met && r.meets_targets;
      rows.push_back(Row()
                         .set("fault", t.faults[f].name)
                         .set("scenario", t.scenarios[s].mission.scenario.name)
                         .set("trials", t.trials)
                         .set("successes", r.successes)
                         .set("safe", r.safe)
                         .set("success_target", t.faults[f].success_target)
                         .set("meets_targets", r.meets_targets)
                         .set("max_tracking_error_m", trajectory ? r.max_err : NAN)
                         .set("max_altitude_loss_m", r.max_loss)
                         .set("failsafe_s", r.failsafe_s)
                         .set("max_true_fov_violation", r.max_beyond_fov)
                         .set("worst", r.worst_reason.empty() ? "-" : r.worst_reason));
      stats->push_back(r);
    }
  }
  return rows;
}

/// faults.csv: per trial the fault, its start, success and safety with their reasons.
void writeFaultCsv(const std::string& path, const FaultTrials& t,
                   const std::vector<runner::TrialOutcome>& out, const sim::SimParams& sim) {
  std::ofstream f(path);
  f << "trial,label,fault_start_s,success,safe,touchdown_mps,max_tilt_deg,flood_messages,"
       "restarts,reason,unsafe_because\n";
  auto clean = [](std::string s) {
    std::replace(s.begin(), s.end(), ',', ';');
    std::replace(s.begin(), s.end(), '"', '\'');
    return "\"" + s + "\"";
  };
  for (std::size_t i = 0; i < out.size(); ++i) {
    const auto& o = out[i];
    const std::string unsafe = unsafeBecause(o, sim);
    f << i << "," << t.labels[i] << "," << t.fault_start_s[i] << "," << o.summary.success << ","
      << unsafe.empty() << "," << (o.touchdown ? o.touchdown->speed_mps : NAN) << ","
      << o.summary.max_tilt_deg << "," << o.flood_messages << "," << o.restarts << ","
      << clean(o.summary.reason) << "," << clean(unsafe) << "\n";
  }
}

/// worst_<fault>_<scenario>.png: the worst trial's path (top view) and altitude, with the
/// reference and the excused window shaded.
void plotWorst(const OutputDirs& dirs, const FaultTrials& t, std::size_t f, const RowStats& r,
               const std::vector<runner::TrialOutcome>& out, const model::CameraMount& mount) {
  const runner::TrialConfig& c = t.configs[r.worst];
  const std::string tag = t.faults[f].name + "_" + c.mission.scenario.name;
  const std::string track = dirs.datum("worst_" + tag + ".dat");
  writeTrack(track, *out[r.worst].evaluator, mount);
  const sim::TimeWindow& w = c.mission.eval.excused.front();
  const bool ref = c.mission.eval.kind == EvaluationSpec::Kind::kTrajectory;
  const std::string verdict = out[r.worst].summary.success ? "succeeded" : "failed";
  std::string gp =
      "set terminal pngcairo size 1400,600 font 'Sans,11' noenhanced\nset grid\n"
      "set output '" +
      dirs.figure("worst_" + tag + ".png") + "'\nset multiplot layout 1,2 title '" +
      t.faults[f].name + ", " + c.mission.scenario.name + ": worst of " + std::to_string(t.trials) +
      " (" + verdict + "; fault at " + num(t.fault_start_s[r.worst], 3) + " s)'\n";
  gp +=
      "set title 'Path (top view)'\nset xlabel 'x_W [m]'\nset ylabel 'y_W [m]'\n"
      "set size ratio -1\n" +
      gateLine(c.mission.scenario.landmark.p_w) + "plot '" + track +
      "' u 2:3 w l lw 2 lc rgb 'black' t 'flown'" +
      (ref ? ", '" + track + "' u 12:13 w l dt 2 lc rgb 'gray40' t 'reference'" : "") + "\n";
  gp += "unset arrow\nset size noratio\nset title 'Altitude (shaded: fault + " + num(kRecoveryS) +
        " s, excused)'\nset xlabel 'time [s]'\nset ylabel 'z_W [m]'\nset object 1 rect from " +
        num(w.t0_s, 6) + ",graph 0 to " + num(w.t1_s, 6) +
        ",graph 1 fc rgb '#ffd0d0' fs solid 0.5 behind\nplot '" + track +
        "' u 1:4 w l lw 2 lc rgb 'black' t 'flown'" +
        (ref ? ", '" + track + "' u 1:14 w l dt 2 lc rgb 'gray40' t 'reference'" : "") +
        "\nunset multiplot\n";
  runGnuplot(dirs.datum("worst_" + tag + ".gp"), gp);
}

std::string notes(const FaultTrials& t) {
  return "Each trial injects one fault at a seeded random time: within the second of three passes "
         "of the 8 m/s quarter circle, 1.0–2.5 s into the mission of gate reach 3 (mission time "
         "runs from the controller's arming). successes: the "
         "Table I / II rules (DESIGN §7) outside [fault start, fault end + " +
         num(kRecoveryS) +
         " s]; a gate reach may take 15 s + the fault's duration to converge. safe: no crash, no "
         "flip (tilt < 80°), no touchdown faster than the vehicle's limit, over the whole flight "
         "(the altitude bound is off so a failsafe landing reaches the ground). Frame drops last " +
         num(kFrameDropWindowS) + " s, the flood " + num(kFloodWindowS) + " s at " +
         num(kFloodRateHz) +
         " malformed messages/s on every flight channel, a restart is a kill "
         "and a respawn " +
         num(kRestartDownS) + " s later, the solver burst " + std::to_string(kSolverBurst) +
         " consecutive failed solves. success_target: the stack must succeed in every trial; "
         "every fault must be safe in every trial. max_tracking_error_m, max_altitude_loss_m and "
         "failsafe_s are the largest over the row's " +
         std::to_string(t.trials) +
         " trials, over the whole flight (fault included); worst: why the worst trial failed.";
}

/// The report: every trial's config from its arming time (kept[i] = {{armed_s}}), the CSVs, the
/// rows, the summary and the worst trial of each row.
int report(const ExperimentOptions& opt, FaultTrials t, const CampaignResults& r) {
  const OutputDirs dirs = OutputDirs::of(opt);
  const auto& out = r.outcomes;
  for (std::size_t i = 0; i < t.seeds.size(); ++i) {
    double t0 = 0;
    t.configs.push_back(trialArmedAt(opt, t, i, r.kept[i].at(0).at(0), &t0));
    t.fault_start_s.push_back(t0);
  }
  writeTrialsCsv(dirs.datum("trials.csv"), t.labels, out);
  writeFaultCsv(dirs.datum("faults.csv"), t, out, opt.stack.sim);

  std::vector<RowStats> stats;
  bool met = true;
  const std::vector<Row> rows = summarise(t, out, opt, &stats, &met);
  writeSummary(dirs.out, "faults", rows, r.wall_s, "Fault campaign", notes(t), opt, r.jobs);
  for (std::size_t f = 0, i = 0; f < t.faults.size(); ++f) {
    for (std::size_t s = 0; s < t.scenarios.size(); ++s, ++i)
      plotWorst(dirs, t, f, stats[i], out, opt.stack.controller.camera_mount);
  }
  return met ? 0 : 1;
}

}  // namespace

Campaign faultsCampaign(const ExperimentOptions& opt) {
  const auto t = std::make_shared<const FaultTrials>(faultTrials(opt));
  // Each trial's arming time, written by the worker that flies it, read back by its keep().
  const auto armed = std::make_shared<std::vector<double>>(t->seeds.size(), 0.0);
  Campaign c;
  c.size = t->seeds.size();
  c.trial = [t, armed, opt](std::size_t i) {
    (*armed)[i] = armingS(opt, *t, i);
    double t0 = 0;
    return trialArmedAt(opt, *t, i, (*armed)[i], &t0);
  };
  c.keep = [armed](std::size_t i, const runner::TrialConfig&, const runner::TrialOutcome&) {
    return KeptData{{(*armed)[i]}};
  };
  c.evaluation = [t, opt](std::size_t i, const KeptData& kept) {
    double t0 = 0;
    return trialArmedAt(opt, *t, i, kept.at(0).at(0), &t0).mission.eval;
  };
  c.report = [t, opt](const CampaignResults& r) { return report(opt, *t, r); };
  return c;
}

}  // namespace pcvpc::experiments
