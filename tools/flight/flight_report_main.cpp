// pcvpc_flight_report --log FILE --scenario NAME|FILE [--speed V] [--passes N]
//                     [--process-stats FILE] [--stalls CSV] [--kill NODE@UTIME] --out DIR
//                     [--no-plots]
// Evaluates a recorded flight (DESIGN §7 criteria): prints the summary, writes DIR/summary.json
// (with a boolean `success`) and the PNG plots (path, altitude, image-space feature track).
// With --kill, NODE was killed at UTIME (CLOCK_REALTIME [us], the log's time base) and respawned:
// the flight is judged as the fault campaign judges a restart, outside [kill, first output of the
// respawned node + 1 s].
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <regex>
#include <sstream>
#include <vector>

#include "pcvpc/estimator/estimator_params.hpp"
#include "pcvpc/experiments/evaluator.hpp"
#include "pcvpc/experiments/gate_sequence.hpp"
#include "pcvpc/experiments/latency.hpp"
#include "pcvpc/experiments/plots.hpp"
#include "pcvpc/experiments/report.hpp"
#include "pcvpc/params/params.hpp"
#include "pcvpc/runner/log_io.hpp"
#include "pcvpc/runner/trial.hpp"
#include "pcvpc/sim/truth_channel.hpp"
#include "pcvpc/transport/channels.hpp"

namespace {
/// One line per command of pcvpc_procman's --stats JSON: name, mean CPU, max RSS, restarts.
std::string processTable(const std::string& json) {
  static const std::regex row(
      "\\{\"name\": \"([^\"]*)\".*?\"restarts\": (\\d+).*?\"cpu_total_s\": ([^,]*), "
      "\"cpu_mean_percent\": ([^,]*), "
      "\"max_rss_mb\": ([^,]*),");
  std::ostringstream o;
  for (auto it = std::sregex_iterator(json.begin(), json.end(), row); it != std::sregex_iterator();
       ++it) {
    o << "    " << std::left << std::setw(14) << (*it)[1].str() << " cpu " << std::setw(8)
      << (*it)[4].str() << " %  (" << (*it)[3].str() << " s)  max rss " << (*it)[5].str()
      << " MB  restarts " << (*it)[2].str() << "\n";
  }
  return o.str().empty() ? std::string("    (no process stats)\n") : o.str();
}
/// The window a restart of a node killed at a CLOCK_REALTIME time excuses: from the kill to 1 s
/// after the respawned node's first output (on its output channel, more than 50 ms after the kill
/// so that the dying process's last messages do not count), in seconds since the first SIM_TRUTH
/// sample (the evaluator's time). Throws params::ConfigError for a bad NODE@UTIME or a node that
/// never came back.
pcvpc::sim::TimeWindow killWindow(const std::string& spec, const std::string& log,
                                  const std::string& truth_log) {
  const auto at = spec.find('@');
  const std::string node = spec.substr(0, at);
  const std::string channel = node == "perception"   ? pcvpc::transport::kTag
                              : node == "estimator"  ? pcvpc::transport::kStateEstimate
                              : node == "controller" ? pcvpc::transport::kControl
                                                     : "";
  std::int64_t kill_utime = 0;
  try {
    if (at == std::string::npos || channel.empty()) throw std::invalid_argument(spec);
    kill_utime = std::stoll(spec.substr(at + 1));
  } catch (const std::exception&) {
    throw pcvpc::params::ConfigError("--kill: '" + spec +
                                     "' is not NODE@UTIME with NODE perception, estimator or "
                                     "controller and UTIME in microseconds");
  }
  std::int64_t start = -1, back = -1;
  pcvpc::runner::readLog(truth_log, [&](const std::string& ch, std::int64_t t, const void*, int) {
    if (ch == pcvpc::sim::kSimTruth && start < 0) start = t;
  });
  pcvpc::runner::readLog(log, [&](const std::string& ch, std::int64_t t, const void*, int) {
    if (ch == channel && back < 0 && t > kill_utime + 50000) back = t;
  });
  if (start < 0 || back < 0) {
    throw pcvpc::params::ConfigError("--kill: no SIM_TRUTH, or no " + channel +
                                     " after the kill of " + node + " (it did not come back)");
  }
  return pcvpc::sim::TimeWindow{1e-6 * static_cast<double>(kill_utime - start),
                                1e-6 * static_cast<double>(back - start) + 1.0};
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Evaluate a recorded flight"};
  std::string log, scenario = "quarter_circle", stats, out, truth_log;
  double speed = 0.0;
  int passes = 0;
  bool no_plots = false;
  app.add_option("--log", log, "flight LCM log")->required();
  app.add_option("--truth-log", truth_log, "separate SIM_* log (when truth was on its own URL)");
  app.add_option("--scenario", scenario,
                 "scenario flown: a name of config/scenarios/ or a YAML file (./pcvpc fly writes "
                 "the one flown to RUN/config/scenario.yaml)");
  app.add_option("--speed", speed, "peak reference speed (0: the scenario's) [m/s]");
  app.add_option("--passes", passes, "trajectory passes (0: the scenario's)");
  app.add_option("--process-stats", stats, "pcvpc_procman --stats JSON (per-process CPU)");
  std::string stalls_csv;
  app.add_option("--stalls", stalls_csv,
                 "pcvpc_stallprobe CSV of machine stalls during the flight");
  app.add_option("--out", out, "output directory")->required();
  app.add_flag("--no-plots", no_plots, "skip the PNG plots");
  std::string config_dir;
  app.add_option(
      "--config-dir", config_dir,
      "configs flown: sim.yaml (camera) and controller.yaml (FOV constraint) for the FOV "
      "margin and the image plot (default: config/ next to the log; built-in defaults "
      "where a file is missing)");
  std::string kill;
  app.add_option(
      "--kill", kill,
      "NODE@UTIME: NODE (perception, estimator, controller) was killed at UTIME "
      "[us, CLOCK_REALTIME]; judge outside [kill, its first output after respawn + 1 s]");
  CLI11_PARSE(app, argc, argv);

  return pcvpc::params::runOrExit2([&] {
    if (config_dir.empty())
      config_dir = (std::filesystem::path(log).parent_path() / "config").string();
    auto flown = [&](const std::string& file) {
      const auto path = std::filesystem::path(config_dir) / file;
      return std::filesystem::exists(path) ? path.string() : std::string();
    };
    const auto sim_params = pcvpc::params::loadParams<pcvpc::sim::SimParams>(flown("sim.yaml"));
    const auto controller_params =
        pcvpc::params::loadParams<pcvpc::controller::ControllerParams>(flown("controller.yaml"));
    // A gate reach is judged in the goal frame of the formulation flown (runner::goalFrameFor).
    auto mission = pcvpc::runner::missionFor(
        pcvpc::sim::withOverrides(pcvpc::sim::loadScenario(scenario), speed, passes, 0.0),
        controller_params);
    mission.eval.image =
        pcvpc::experiments::ImageBounds::of(sim_params.camera, controller_params.ocp);
    std::string fault_json;
    if (!kill.empty()) {
      const auto w = killWindow(kill, log, truth_log.empty() ? log : truth_log);
      mission.eval.excused.push_back(w);
      fault_json = ", \"fault_window_s\": [" + pcvpc::experiments::num(w.t0_s, 6) + ", " +
                   pcvpc::experiments::num(w.t1_s, 6) + "]";
      std::cerr << "judged outside the fault window [" << w.t0_s << ", " << w.t1_s
                << "] s after the start" << std::endl;
    }
    pcvpc::experiments::FlightEvaluator eval(mission.eval);
    // The log's flight only: a log recorded on a bus shared with another stack holds both.
    const std::int64_t flight = pcvpc::runner::logFlightId(log);
    auto feed = [&](const std::string& ch, std::int64_t t, const void* d, int n) {
      if (!pcvpc::runner::ofFlight(d, n, flight)) return;
      eval.observe(ch, t, d, n);
    };
    // The truth log (SIM_* on its own URL) is merged into the flight log in time order: the
    // evaluator judges each message at its time since the first SIM_TRUTH sample, so a CONTROL
    // fed before any truth would be judged at time 0 (outside every excused window).
    struct Recorded {
      std::string channel;
      std::int64_t t;
      std::vector<std::uint8_t> data;
    };
    std::vector<Recorded> truth;
    if (!truth_log.empty() && std::filesystem::exists(truth_log)) {
      pcvpc::runner::readLog(
          truth_log, [&](const std::string& ch, std::int64_t t, const void* d, int n) {
            const auto* p = static_cast<const std::uint8_t*>(d);
            truth.push_back(Recorded{ch, t, std::vector<std::uint8_t>(p, p + n)});
          });
    }
    std::size_t next_truth = 0;
    auto feedTruthUpTo = [&](std::int64_t t) {
      for (; next_truth < truth.size() && truth[next_truth].t <= t; ++next_truth) {
        const Recorded& r = truth[next_truth];
        feed(r.channel, r.t, r.data.data(), static_cast<int>(r.data.size()));
      }
    };
    const auto events = pcvpc::runner::readLog(
        log, [&](const std::string& ch, std::int64_t t, const void* d, int n) {
          feedTruthUpTo(t);
          feed(ch, t, d, n);
        });
    feedTruthUpTo(INT64_MAX);
    const auto s = eval.summary();
    std::string processes = "[]";
    if (!stats.empty() && std::filesystem::exists(stats)) {
      std::ifstream f(stats);
      std::stringstream ss;
      ss << f.rdbuf();
      processes = ss.str();
      while (!processes.empty() && (processes.back() == '\n' || processes.back() == ' '))
        processes.pop_back();
    }
    std::vector<pcvpc::bench::Stall> stalls;
    const bool have_stalls = !stalls_csv.empty() && std::filesystem::exists(stalls_csv);
    if (have_stalls) stalls = pcvpc::bench::readStallCsv(stalls_csv);
    const auto lat = pcvpc::experiments::analyseLatency(log, stalls);
    using Frame = pcvpc::experiments::LatencyAnalysis::Frame;
    const pcvpc::bench::Samples latency = lat.stage(&Frame::control_ms);
    const pcvpc::bench::Samples latency_clear = lat.stage(&Frame::control_ms, true);
    const auto stall_count = pcvpc::bench::countStalls(stalls, pcvpc::experiments::kLatencyStallMs);
    std::filesystem::create_directories(out);
    std::string json = s.toJson();
    json.pop_back();  // '}'
    json += ", \"latency_p50_ms\": " + pcvpc::experiments::num(latency.percentile(50), 6) +
            ", \"latency_p99_ms\": " + pcvpc::experiments::num(latency.percentile(99), 6);
    if (have_stalls) {
      json += ", \"latency_p99_ms_no_stall\": " +
              pcvpc::experiments::num(latency_clear.percentile(99), 6) +
              ", \"stall_frames\": " + std::to_string(lat.stallFrames()) +
              ", \"machine_stalls_5ms\": " + std::to_string(stall_count.count) +
              ", \"machine_stall_max_ms\": " + pcvpc::experiments::num(stall_count.worst_ms, 6);
    }
    json += fault_json;
    // A gate sequence is judged by its gates (truth), not by tracking one landmark.
    const bool gates =
        mission.mission.type == "trajectory" && mission.mission.trajectory == "gates";
    pcvpc::experiments::SequenceJudgement seq;
    if (gates) {
      seq = pcvpc::experiments::judgeSequence(
          mission.scenario, eval.track(), controller_params.camera_mount, mission.eval.image,
          s.sim_state == "failed",
          pcvpc::params::loadParams<pcvpc::estimator::EstimatorParams>(flown("estimator.yaml"))
              .handover_distance_m);
      json += ", \"gate_sequence\": {\"success\": " + std::string(seq.success ? "true" : "false") +
              ", \"gates_inside\": " + std::to_string(seq.gates_inside) +
              ", \"gates\": " + std::to_string(seq.crossings.size()) +
              ", \"course_time_s\": " + pcvpc::experiments::num(seq.course_time_s, 6) +
              ", \"blind_s_max\": " + pcvpc::experiments::num(seq.blind_s_max, 6) + "}";
    }
    json += ", \"log_events\": " + std::to_string(events) + ", \"processes\": " + processes + "}";
    std::ofstream(out + "/summary.json") << json << "\n";
    int plots = 0;
    if (!no_plots)
      plots = pcvpc::experiments::writeFlightPlots(out, eval, mission.scenario.landmark.p_w);

    std::cout << std::fixed << std::setprecision(3);
    std::cout << "flight " << scenario << " at " << speed
              << " m/s: " << (s.success ? "SUCCESS" : "FAILED")
              << (s.reason.empty() ? "" : " (" + s.reason + ")") << "\n"
              << "  duration " << s.duration_s << " s, frames " << s.frames << ", detections "
              << s.detections << "\n  tracking error rmse " << s.tracking_rmse_m << " m, max "
              << s.tracking_max_m << " m; final position error " << s.final_position_error_m
              << " m\n"
              << "  min FOV margin: plan " << s.min_plan_fov_margin << ", true "
              << s.min_true_fov_margin << "; tag lost total " << s.tag_lost_total_s
              << " s, longest " << s.tag_lost_longest_s << " s\n"
              << "  solve p50 " << s.solve_p50_ms << " ms, p99 " << s.solve_p99_ms
              << " ms; solver failures " << s.solver_failures << "\n"
              << "  image exposure -> CONTROL latency p50 " << latency.percentile(50) << " ms, p99 "
              << latency.percentile(99) << " ms over " << latency.size() << " detections ("
              << lat.unfused_detections << " never fused, " << lat.unanswered_detections
              << " after the last fresh CONTROL)\n";
    if (have_stalls) {
      std::cout << "  machine stalls (CPU unavailable >= " << pcvpc::experiments::kLatencyStallMs
                << " ms): " << stall_count.count << ", worst " << stall_count.worst_ms << " ms; "
                << lat.stallFrames() << " frames overlapped one; p99 of the others "
                << latency_clear.percentile(99) << " ms\n";
    }
    if (gates) {
      std::cout << "  gate sequence: " << (seq.success ? "SUCCESS" : "FAILED") << ", "
                << seq.gates_inside << " gates crossed inside their opening in order (margins";
      for (const auto& c : seq.crossings) std::cout << " " << c.margin_m;
      std::cout << " m), course time " << seq.course_time_s << " s, current tag out of view at "
                << "most " << seq.blind_s_max << " s" << (seq.crashed ? ", crashed" : "")
                << " (the tracking judgement above is of the first tag only)\n";
    }
    std::cout << "  per-process CPU (pcvpc_procman):\n"
              << processTable(processes) << "  wrote " << out << "/summary.json and " << plots
              << " plots\n";
    return (gates ? seq.success : s.success) ? 0 : 3;
  });
}
