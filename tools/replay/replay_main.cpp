// pcvpc_replay --log FILE --node controller|estimator|perception [--config FILE] --out DIR
// Offline tuning: feeds one node's recorded inputs from a flight log, in time order and as fast as
// possible (the node sees the recorded receive times as its clock), writes its outputs to
// DIR/replay.lcmlog and DIR/report.json (per step: solve time, cost terms, FOV margin, or
// estimate/detection deltas, and the difference to the recorded outputs) and DIR/summary.txt.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

#include "pcvpc/controller/controller_node.hpp"
#include "pcvpc/estimator/estimator_node.hpp"
#include "pcvpc/model/bearing.hpp"
#include "pcvpc/params/params.hpp"
#include "pcvpc/perception/perception_node.hpp"
#include "pcvpc/runner/log_io.hpp"
#include "pcvpc/runner/report.hpp"
#include "pcvpc/runner/trial.hpp"
#include "pcvpc/tools/bench.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"

namespace {

using namespace pcvpc;

struct Recorded {
  std::string channel;
  std::int64_t t;
  std::vector<std::uint8_t> data;
};

constexpr int kDigits = 7;  // significant digits in report.json

double angleBetween(const double (&a)[3], const double (&b)[3]) {
  const model::Vec3 x(a[0], a[1], a[2]), y(b[0], b[1], b[2]);
  return std::atan2(x.cross(y).norm(), x.dot(y));
}

double quatAngle(const double (&a)[4], const double (&b)[4]) {
  return model::quatLog(model::fromWxyz(a).conjugate() * model::fromWxyz(b)).norm();
}

/// Phase of a node's periodic output in a log that may also hold event-driven messages of the same
/// channel: the densest 1 ms bin of t mod period, refined to the median of that bin.
std::int64_t tickPhase(const std::vector<std::int64_t>& times, std::int64_t period) {
  const std::int64_t bins = std::max<std::int64_t>(1, period / 1000);
  std::vector<std::vector<std::int64_t>> hist(static_cast<std::size_t>(bins));
  for (std::int64_t t : times) {
    const std::int64_t m = ((t % period) + period) % period;
    hist[static_cast<std::size_t>(std::min(bins - 1, m * bins / period))].push_back(m);
  }
  auto& best = *std::max_element(hist.begin(), hist.end(),
                                 [](const auto& a, const auto& b) { return a.size() < b.size(); });
  std::nth_element(best.begin(), best.begin() + static_cast<long>(best.size() / 2), best.end());
  const std::int64_t phase = best[best.size() / 2];
  return times.front() - (((times.front() % period) + period) % period) + phase;
}

/// Median delay from a STATE_ESTIMATE in the log to the MPC_PLAN solved from it (the last estimate
/// with that utime logged before the plan); 0 when nothing pairs up.
std::int64_t controllerInputLatency(const std::vector<Recorded>& inputs,
                                    const std::vector<Recorded>& plans) {
  std::multimap<std::int64_t, std::int64_t> est_t;  // estimate utime -> log time
  transport::InputCounters c;
  for (const auto& r : inputs) {
    if (r.channel != transport::kStateEstimate) continue;
    if (auto m = transport::decodeChecked<state_estimate_t>(
            r.data.data(), static_cast<int>(r.data.size()), r.t, &c)) {
      est_t.emplace(m->utime, r.t);
    }
  }
  std::vector<std::int64_t> d;
  for (const auto& r : plans) {
    auto m = transport::decodeChecked<mpc_plan_t>(r.data.data(), static_cast<int>(r.data.size()),
                                                  r.t, &c);
    if (!m) continue;
    std::int64_t best = -1;
    for (auto [it, end] = est_t.equal_range(m->estimate_utime); it != end; ++it) {
      if (it->second <= r.t) best = std::max(best, it->second);
    }
    if (best >= 0) d.push_back(r.t - best);
  }
  if (d.empty()) return 0;
  std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Replay one node's recorded inputs from a flight log"};
  std::string log, node_name, config, out;
  std::string input_latency = "auto";
  app.add_option("--log", log, "flight LCM log")->required()->check(CLI::ExistingFile);
  app.add_option("--node", node_name, "node to replay")
      ->required()
      ->check(CLI::IsMember({"controller", "estimator", "perception"}));
  app.add_option("--config", config,
                 "the node's params YAML (default: the flight's <log dir>/config/<node>.yaml if "
                 "present, else built-in defaults)");
  app.add_option("--out", out, "output directory")->required();
  app.add_option(
         "--input-latency-us", input_latency,
         "hand each input to the node this long after its log time [us], 0..1000000, or "
         "auto: for the controller the median delay in the log from an estimate to the plan "
         "solved from it (the lockstep runner's modelled latency), 0 for the other nodes")
      ->check(CLI::IsMember({"auto"}) | CLI::Range(std::int64_t{0}, std::int64_t{1000000}));
  CLI11_PARSE(app, argc, argv);

  return params::runOrExit2([&] {
    if (config.empty()) {
      const auto guess =
          std::filesystem::path(log).parent_path() / "config" / (node_name + ".yaml");
      if (std::filesystem::exists(guess)) config = guess.string();
    }
    std::unique_ptr<transport::Node> node;
    if (node_name == "controller") {
      // Inputs are handed over after --input-latency-us, the lockstep runner's model of the solve.
      node = std::make_unique<controller::ControllerNode>(
          runner::withModelledLatency(params::loadParams<controller::ControllerParams>(config)));
    } else if (node_name == "estimator") {
      node = std::make_unique<estimator::EstimatorNode>(
          params::loadParams<estimator::EstimatorParams>(config));
    } else {
      node = std::make_unique<perception::PerceptionNode>(
          params::loadParams<perception::PerceptionParams>(config));
    }
    std::filesystem::create_directories(out);

    // Read the whole log: inputs of the node and its recorded outputs.
    const auto inputs = node->inputChannels();
    const std::vector<std::string> outputs =
        node_name == "controller"
            ? std::vector<std::string>{transport::kMpcPlan, transport::kControl,
                                       transport::kReference}
        : node_name == "estimator" ? std::vector<std::string>{transport::kStateEstimate}
                                   : std::vector<std::string>{transport::kTag};
    std::vector<Recorded> in_events;
    std::map<std::string, std::vector<Recorded>> recorded;
    runner::readLog(log, [&](const std::string& ch, std::int64_t t, const void* d, int n) {
      const auto* p = static_cast<const std::uint8_t*>(d);
      if (std::find(inputs.begin(), inputs.end(), ch) != inputs.end()) {
        in_events.push_back({ch, t, std::vector<std::uint8_t>(p, p + n)});
      } else if (std::find(outputs.begin(), outputs.end(), ch) != outputs.end()) {
        recorded[ch].push_back({ch, t, std::vector<std::uint8_t>(p, p + n)});
      }
    });
    if (in_events.empty()) throw std::runtime_error("no " + node_name + " inputs in " + log);

    runner::LogWriter writer(out + "/replay.lcmlog");
    std::vector<Recorded> produced;
    transport::CallbackPublisher pub([&](const std::string& ch, const void* d, int n) {
      const auto* p = static_cast<const std::uint8_t*>(d);
      produced.push_back({ch, 0, std::vector<std::uint8_t>(p, p + n)});
    });
    auto flush = [&](std::int64_t t) {
      for (auto& r : produced) {
        r.t = t;
        writer.write(r.channel, t, r.data.data(), static_cast<int>(r.data.size()));
      }
    };
    std::vector<Recorded> all_out;
    const std::int64_t period = node->tickPeriodUs();
    std::int64_t next_tick = period > 0 ? in_events.front().t + period : INT64_MAX;
    // Keep the recorded tick phase when the log has the node's periodic output (the controller's
    // playback, the estimator's fixed-rate estimates): the controller's plans depend on it.
    const std::string periodic = node_name == "controller"  ? transport::kControl
                                 : node_name == "estimator" ? transport::kStateEstimate
                                                            : "";
    if (period > 0 && !periodic.empty() && !recorded[periodic].empty()) {
      std::vector<std::int64_t> times;
      for (const auto& r : recorded[periodic]) times.push_back(r.t);
      next_tick = tickPhase(times, period);
      while (next_tick <= in_events.front().t) next_tick += period;
    }
    std::int64_t input_latency_us = 0;
    if (input_latency != "auto") {
      input_latency_us = std::stoll(input_latency);
    } else if (node_name == "controller") {
      input_latency_us = controllerInputLatency(in_events, recorded[transport::kMpcPlan]);
    }
    const auto wall0 = std::chrono::steady_clock::now();
    for (auto e : in_events) {
      e.t += input_latency_us;
      while (next_tick <= e.t) {
        node->tick(next_tick, pub);
        flush(next_tick);
        all_out.insert(all_out.end(), produced.begin(), produced.end());
        produced.clear();
        next_tick += period;
      }
      node->receive(e.channel, e.data.data(), static_cast<int>(e.data.size()), e.t, pub);
      flush(e.t);
      all_out.insert(all_out.end(), produced.begin(), produced.end());
      produced.clear();
    }
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

    // Per-step report and comparison to the recorded outputs.
    std::ostringstream steps;
    std::ostringstream summary;
    transport::InputCounters c;
    int n_steps = 0, matched = 0;
    tools::Samples solve_ms, diff_u0, diff_cost, margin, diff_v, diff_att, diff_bearing, diff_d,
        det_mismatch;
    if (node_name == "controller") {
      // A replayed plan is compared with the recorded plan of the same estimate whose start is
      // nearest: the estimator publishes a second estimate with the same IMU time right after
      // fusing a detection and the controller solves both (a lockstep log pairs them exactly by
      // start); in a real-time log the recorded starts are the controller's wall-clock receive
      // times plus its predicted solve time, which the replay only approximates.
      std::multimap<std::int64_t, mpc_plan_t> rec;
      for (const auto& r : recorded[transport::kMpcPlan]) {
        if (auto m = transport::decodeChecked<mpc_plan_t>(
                r.data.data(), static_cast<int>(r.data.size()), r.t, &c)) {
          rec.emplace(m->estimate_utime, *m);
        }
      }
      tools::Samples start_diff_us;
      for (const auto& o : all_out) {
        if (o.channel != transport::kMpcPlan) continue;
        auto m = transport::decodeChecked<mpc_plan_t>(
            o.data.data(), static_cast<int>(o.data.size()), transport::kNoReceiverClock, &c);
        if (!m) continue;
        solve_ms.add(m->solve_ms);
        margin.add(m->min_image_margin);
        double du = NAN, dj = NAN, ds = NAN;
        const mpc_plan_t* match = nullptr;
        for (auto [it, end] = rec.equal_range(m->estimate_utime); it != end; ++it) {
          if (!match || std::llabs(it->second.start_utime - m->start_utime) <
                            std::llabs(match->start_utime - m->start_utime)) {
            match = &it->second;
          }
        }
        if (match && !match->u.empty() && !m->u.empty()) {
          du = 0;
          for (int j = 0; j < 4; ++j) du = std::max(du, std::abs(m->u[0][j] - match->u[0][j]));
          dj = m->cost_total - match->cost_total;
          ds = static_cast<double>(m->start_utime - match->start_utime);
          diff_u0.add(du);
          diff_cost.add(std::abs(dj));
          start_diff_us.add(std::abs(ds));
          ++matched;
        }
        steps << (n_steps ? ",\n  " : "\n  ") << "{\"estimate_utime\": " << m->estimate_utime
              << ", \"solve_ms\": " << runner::num(m->solve_ms, kDigits)
              << ", \"iterations\": " << m->iterations << ", \"status\": " << m->status
              << ", \"cost_total\": " << runner::num(m->cost_total, kDigits)
              << ", \"cost_visual\": " << runner::num(m->cost_visual, kDigits)
              << ", \"cost_perception\": " << runner::num(m->cost_perception, kDigits)
              << ", \"cost_action\": " << runner::num(m->cost_action, kDigits)
              << ", \"cost_input\": " << runner::num(m->cost_input, kDigits)
              << ", \"min_image_margin\": " << runner::num(m->min_image_margin, kDigits)
              << ", \"u0\": [" << runner::num(m->u[0][0], kDigits) << ", "
              << runner::num(m->u[0][1], kDigits) << ", " << runner::num(m->u[0][2], kDigits)
              << ", " << runner::num(m->u[0][3], kDigits) << "]"
              << ", \"diff_u0_max\": " << runner::num(du, kDigits)
              << ", \"diff_cost\": " << runner::num(dj, kDigits)
              << ", \"diff_start_us\": " << runner::num(ds, kDigits) << "}";
        ++n_steps;
      }
      summary << "input latency " << input_latency_us << " us; solves " << n_steps
              << " (matched to recorded " << matched
              << " by estimate, plan starts differing by p50 " << start_diff_us.percentile(50)
              << " us); solve ms p50 " << solve_ms.percentile(50) << ", p99 "
              << solve_ms.percentile(99) << ", max " << solve_ms.max() << "; min FOV margin "
              << (margin.values().empty()
                      ? NAN
                      : *std::min_element(margin.values().begin(), margin.values().end()))
              << "; |u0 - recorded| mean " << diff_u0.mean() << ", max " << diff_u0.max()
              << "; |cost - recorded| mean " << diff_cost.mean() << "\n";
    } else if (node_name == "estimator") {
      std::map<std::int64_t, state_estimate_t> rec;
      for (const auto& r : recorded[transport::kStateEstimate]) {
        if (auto m = transport::decodeChecked<state_estimate_t>(
                r.data.data(), static_cast<int>(r.data.size()), r.t, &c))
          rec[m->utime] = *m;
      }
      for (const auto& o : all_out) {
        auto m = transport::decodeChecked<state_estimate_t>(
            o.data.data(), static_cast<int>(o.data.size()), transport::kNoReceiverClock, &c);
        if (!m) continue;
        double dv = NAN, da = NAN, db = NAN, dd = NAN;
        // Nearest recorded estimate (tick phases may differ by up to one IMU period).
        auto it = rec.lower_bound(m->utime);
        if (it != rec.begin() && (it == rec.end() || std::llabs(std::prev(it)->first - m->utime) <
                                                         std::llabs(it->first - m->utime)))
          --it;
        if (it != rec.end() && std::llabs(it->first - m->utime) <= 5000) {
          const auto& r = it->second;
          dv = std::sqrt(std::pow(m->v_w[0] - r.v_w[0], 2) + std::pow(m->v_w[1] - r.v_w[1], 2) +
                         std::pow(m->v_w[2] - r.v_w[2], 2));
          da = quatAngle(m->q_wb, r.q_wb);
          const model::Vec3 nb = model::bearingOf(model::fromWxyz(m->q_cl)),
                            rb = model::bearingOf(model::fromWxyz(r.q_cl));
          db = std::atan2(nb.cross(rb).norm(), nb.dot(rb));
          dd = m->distance - r.distance;
          diff_v.add(dv);
          diff_att.add(da);
          diff_bearing.add(db);
          diff_d.add(std::abs(dd));
          ++matched;
        }
        steps << (n_steps ? ",\n  " : "\n  ") << "{\"utime\": " << m->utime
              << ", \"feature_valid\": " << (m->feature_valid ? "true" : "false")
              << ", \"flags\": " << m->flags << ", \"diff_v_mps\": " << runner::num(dv, kDigits)
              << ", \"diff_att_rad\": " << runner::num(da, kDigits)
              << ", \"diff_bearing_rad\": " << runner::num(db, kDigits)
              << ", \"diff_distance_m\": " << runner::num(dd, kDigits) << "}";
        ++n_steps;
      }
      summary << "estimates " << n_steps << " (matched to recorded " << matched << "); |dv| mean "
              << diff_v.mean() << " m/s, max " << diff_v.max() << "; attitude diff max "
              << diff_att.max() << " rad; bearing diff max " << diff_bearing.max()
              << " rad; |dd| max " << diff_d.max() << " m\n";
    } else {
      std::map<std::int64_t, tag_detection_t> rec;
      for (const auto& r : recorded[transport::kTag]) {
        if (auto m = transport::decodeChecked<tag_detection_t>(
                r.data.data(), static_cast<int>(r.data.size()), r.t, &c))
          rec[m->utime] = *m;
      }
      int detected = 0;
      for (const auto& o : all_out) {
        auto m = transport::decodeChecked<tag_detection_t>(
            o.data.data(), static_cast<int>(o.data.size()), transport::kNoReceiverClock, &c);
        if (!m) continue;
        detected += m->detected ? 1 : 0;
        double db = NAN, dd = NAN;
        int mismatch = 0;
        auto it = rec.find(m->utime);
        if (it != rec.end()) {
          mismatch = it->second.detected != m->detected;
          det_mismatch.add(mismatch);
          if (m->detected && it->second.detected) {
            db = angleBetween(m->bearing, it->second.bearing);
            dd = m->distance - it->second.distance;
            diff_bearing.add(db);
            diff_d.add(std::abs(dd));
          }
          ++matched;
        }
        const double proc_ms = 1e-3 * static_cast<double>(m->processed_utime - m->utime);
        steps << (n_steps ? ",\n  " : "\n  ") << "{\"utime\": " << m->utime
              << ", \"detected\": " << (m->detected ? "true" : "false") << ", \"reason\": \""
              << m->reason << "\", \"distance_m\": " << runner::num(m->distance, kDigits)
              << ", \"reprojection_error_px\": " << runner::num(m->reprojection_error_px, kDigits)
              << ", \"latency_ms\": " << runner::num(proc_ms, kDigits)
              << ", \"detection_mismatch\": " << mismatch
              << ", \"diff_bearing_rad\": " << runner::num(db, kDigits)
              << ", \"diff_distance_m\": " << runner::num(dd, kDigits) << "}";
        ++n_steps;
      }
      summary << "frames " << n_steps << ", detected " << detected << " (matched to recorded "
              << matched << "); detection mismatches "
              << det_mismatch.mean() * det_mismatch.values().size() << "; bearing diff max "
              << diff_bearing.max() << " rad; |dd| max " << diff_d.max() << " m\n";
    }
    std::ofstream(out + "/report.json")
        << "{\"node\": \"" << node_name << "\", \"log\": \"" << log << "\", \"config\": \""
        << config << "\", \"inputs\": " << in_events.size() << ", \"outputs\": " << all_out.size()
        << ", \"wall_s\": " << runner::num(wall_s, kDigits) << ", \"steps\": [" << steps.str()
        << "\n]}\n";
    const std::string text = "replay " + node_name + " of " + log + ": " +
                             std::to_string(in_events.size()) + " inputs, " +
                             std::to_string(all_out.size()) + " outputs in " +
                             runner::num(wall_s, kDigits) + " s\n" + summary.str();
    std::ofstream(out + "/summary.txt") << text;
    std::cout << text;
    return 0;
  });
}
