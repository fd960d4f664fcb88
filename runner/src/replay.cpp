#include "pcvpc/runner/replay.hpp"

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "pcvpc/bench/bench.hpp"
#include "pcvpc/controller/controller_node.hpp"
#include "pcvpc/estimator/estimator_node.hpp"
#include "pcvpc/evaluation/report.hpp"
#include "pcvpc/model/bearing.hpp"
#include "pcvpc/params/params.hpp"
#include "pcvpc/perception/perception_node.hpp"
#include "pcvpc/runner/log_io.hpp"
#include "pcvpc/runner/trial.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/flight.hpp"
#include "pcvpc/transport/hygiene.hpp"

namespace pcvpc::runner {

using evaluation::num;

namespace {

constexpr int kDigits = 7;  // significant digits in report.json

double angleBetween(const double (&a)[3], const double (&b)[3]) {
  const model::Vec3 x(a[0], a[1], a[2]), y(b[0], b[1], b[2]);
  return std::atan2(x.cross(y).norm(), x.dot(y));
}

double quatAngle(const double (&a)[4], const double (&b)[4]) {
  return model::quatLog(model::fromWxyz(a).conjugate() * model::fromWxyz(b)).norm();
}

double minOf(const bench::Samples& s) {
  return s.values().empty() ? NAN : *std::min_element(s.values().begin(), s.values().end());
}

/// The messages of `recorded` that decode as Msg, keyed by key(msg) (a multimap keeps them all).
template <class Msg, class Map, class Key>
Map decodeRecorded(const std::vector<LoggedMessage>& recorded, Key key) {
  Map out;
  transport::InputCounters c;
  for (const auto& r : recorded) {
    if (auto m = transport::decodeChecked<Msg>(r.data.data(), static_cast<int>(r.data.size()), r.t,
                                               &c)) {
      out.emplace(key(*m), *m);
    }
  }
  return out;
}

template <class Msg>
std::optional<Msg> decodeOutput(const LoggedMessage& o, transport::InputCounters& c) {
  return transport::decodeChecked<Msg>(o.data.data(), static_cast<int>(o.data.size()),
                                       transport::kNoReceiverClock, &c);
}

const std::vector<LoggedMessage>& recordedOn(const NodeLog& log, const std::string& channel) {
  static const std::vector<LoggedMessage> kNone;
  const auto it = log.recorded.find(channel);
  return it == log.recorded.end() ? kNone : it->second;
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
std::int64_t controllerInputLatency(const std::vector<LoggedMessage>& inputs,
                                    const std::vector<LoggedMessage>& plans) {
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

/// The channel of the node's periodic output, whose recorded phase the replay keeps.
std::string periodicChannel(ReplayNode kind) {
  switch (kind) {
    case ReplayNode::kController:
      return transport::kControl;
    case ReplayNode::kEstimator:
      return transport::kStateEstimate;
    case ReplayNode::kPerception:
      break;
  }
  return "";
}

/// The recorded plan of the same estimate whose start is nearest `plan`'s, or nullptr.
const mpc_plan_t* nearestRecordedPlan(const std::multimap<std::int64_t, mpc_plan_t>& recorded,
                                      const mpc_plan_t& plan) {
  const mpc_plan_t* match = nullptr;
  for (auto [it, end] = recorded.equal_range(plan.estimate_utime); it != end; ++it) {
    if (!match || std::llabs(it->second.start_utime - plan.start_utime) <
                      std::llabs(match->start_utime - plan.start_utime)) {
      match = &it->second;
    }
  }
  return match;
}

std::string planStepJson(const mpc_plan_t& m, double du, double dj, double ds) {
  std::ostringstream s;
  s << "{\"estimate_utime\": " << m.estimate_utime << ", \"solve_ms\": " << num(m.solve_ms, kDigits)
    << ", \"iterations\": " << m.iterations << ", \"status\": " << m.status
    << ", \"cost_total\": " << num(m.cost_total, kDigits)
    << ", \"cost_visual\": " << num(m.cost_visual, kDigits)
    << ", \"cost_perception\": " << num(m.cost_perception, kDigits)
    << ", \"cost_action\": " << num(m.cost_action, kDigits)
    << ", \"cost_input\": " << num(m.cost_input, kDigits)
    << ", \"min_image_margin\": " << num(m.min_image_margin, kDigits) << ", \"u0\": ["
    << num(m.u[0][0], kDigits) << ", " << num(m.u[0][1], kDigits) << ", " << num(m.u[0][2], kDigits)
    << ", " << num(m.u[0][3], kDigits) << "]"
    << ", \"diff_u0_max\": " << num(du, kDigits) << ", \"diff_cost\": " << num(dj, kDigits)
    << ", \"diff_start_us\": " << num(ds, kDigits) << "}";
  return s.str();
}

/// Each replayed plan against the recorded plan of the same estimate whose start is nearest: the
/// estimator publishes a second estimate with the same IMU time right after fusing a detection and
/// the controller solves both (a lockstep log pairs them exactly by start); in a real-time log the
/// recorded starts are the controller's wall-clock receive times plus its predicted solve time,
/// which the replay only approximates.
ReplayComparison compareController(const std::vector<LoggedMessage>& outputs, const NodeLog& log,
                                   std::int64_t input_latency_us) {
  const auto rec = decodeRecorded<mpc_plan_t, std::multimap<std::int64_t, mpc_plan_t>>(
      recordedOn(log, transport::kMpcPlan), [](const mpc_plan_t& m) { return m.estimate_utime; });
  ReplayComparison r;
  transport::InputCounters c;
  bench::Samples solve_ms, diff_u0, diff_cost, margin, start_diff_us;
  for (const auto& o : outputs) {
    if (o.channel != transport::kMpcPlan) continue;
    const auto m = decodeOutput<mpc_plan_t>(o, c);
    if (!m) continue;
    solve_ms.add(m->solve_ms);
    margin.add(m->min_image_margin);
    double du = NAN, dj = NAN, ds = NAN;
    const mpc_plan_t* match = nearestRecordedPlan(rec, *m);
    if (match && !match->u.empty() && !m->u.empty()) {
      du = 0;
      for (int j = 0; j < 4; ++j) du = std::max(du, std::abs(m->u[0][j] - match->u[0][j]));
      dj = m->cost_total - match->cost_total;
      ds = static_cast<double>(m->start_utime - match->start_utime);
      diff_u0.add(du);
      diff_cost.add(std::abs(dj));
      start_diff_us.add(std::abs(ds));
      ++r.matched;
    }
    r.steps_json.push_back(planStepJson(*m, du, dj, ds));
    ++r.steps;
  }
  std::ostringstream summary;
  summary << "input latency " << input_latency_us << " us; solves " << r.steps
          << " (matched to recorded " << r.matched << " by estimate, plan starts differing by p50 "
          << start_diff_us.percentile(50) << " us); solve ms p50 " << solve_ms.percentile(50)
          << ", p99 " << solve_ms.percentile(99) << ", max " << solve_ms.max()
          << "; min FOV margin " << minOf(margin) << "; |u0 - recorded| mean " << diff_u0.mean()
          << ", max " << diff_u0.max() << "; |cost - recorded| mean " << diff_cost.mean() << "\n";
  r.summary = summary.str();
  r.max_diff = diff_u0.max();
  return r;
}

/// The recorded estimate nearest in time to `utime` within 5 ms (tick phases may differ by up to
/// one IMU period), or nullptr.
const state_estimate_t* nearestRecordedEstimate(const std::map<std::int64_t, state_estimate_t>& rec,
                                                std::int64_t utime) {
  auto it = rec.lower_bound(utime);
  if (it != rec.begin() &&
      (it == rec.end() || std::llabs(std::prev(it)->first - utime) < std::llabs(it->first - utime)))
    --it;
  return it != rec.end() && std::llabs(it->first - utime) <= 5000 ? &it->second : nullptr;
}

/// Each replayed estimate against the recorded one nearest in time.
ReplayComparison compareEstimator(const std::vector<LoggedMessage>& outputs, const NodeLog& log) {
  const auto rec = decodeRecorded<state_estimate_t, std::map<std::int64_t, state_estimate_t>>(
      recordedOn(log, transport::kStateEstimate),
      [](const state_estimate_t& m) { return m.utime; });
  ReplayComparison r;
  transport::InputCounters c;
  bench::Samples diff_v, diff_att, diff_bearing, diff_d;
  for (const auto& o : outputs) {
    const auto m = decodeOutput<state_estimate_t>(o, c);
    if (!m) continue;
    double dv = NAN, da = NAN, db = NAN, dd = NAN;
    if (const state_estimate_t* e = nearestRecordedEstimate(rec, m->utime)) {
      dv = std::sqrt(std::pow(m->v_w[0] - e->v_w[0], 2) + std::pow(m->v_w[1] - e->v_w[1], 2) +
                     std::pow(m->v_w[2] - e->v_w[2], 2));
      da = quatAngle(m->q_wb, e->q_wb);
      const model::Vec3 nb = model::bearingOf(model::fromWxyz(m->q_cl)),
                        rb = model::bearingOf(model::fromWxyz(e->q_cl));
      db = std::atan2(nb.cross(rb).norm(), nb.dot(rb));
      dd = m->distance - e->distance;
      diff_v.add(dv);
      diff_att.add(da);
      diff_bearing.add(db);
      diff_d.add(std::abs(dd));
      ++r.matched;
    }
    std::ostringstream s;
    s << "{\"utime\": " << m->utime
      << ", \"feature_valid\": " << (m->feature_valid ? "true" : "false")
      << ", \"flags\": " << m->flags << ", \"diff_v_mps\": " << num(dv, kDigits)
      << ", \"diff_att_rad\": " << num(da, kDigits)
      << ", \"diff_bearing_rad\": " << num(db, kDigits)
      << ", \"diff_distance_m\": " << num(dd, kDigits) << "}";
    r.steps_json.push_back(s.str());
    ++r.steps;
  }
  std::ostringstream summary;
  summary << "estimates " << r.steps << " (matched to recorded " << r.matched << "); |dv| mean "
          << diff_v.mean() << " m/s, max " << diff_v.max() << "; attitude diff max "
          << diff_att.max() << " rad; bearing diff max " << diff_bearing.max() << " rad; |dd| max "
          << diff_d.max() << " m\n";
  r.summary = summary.str();
  r.max_diff = diff_v.max();
  return r;
}

/// Each replayed detection against the recorded one of the same image.
ReplayComparison comparePerception(const std::vector<LoggedMessage>& outputs, const NodeLog& log) {
  const auto rec = decodeRecorded<tag_detection_t, std::map<std::int64_t, tag_detection_t>>(
      recordedOn(log, transport::kTag), [](const tag_detection_t& m) { return m.utime; });
  ReplayComparison r;
  transport::InputCounters c;
  bench::Samples diff_bearing, diff_d, det_mismatch;
  int detected = 0;
  for (const auto& o : outputs) {
    const auto m = decodeOutput<tag_detection_t>(o, c);
    if (!m) continue;
    detected += m->detected ? 1 : 0;
    double db = NAN, dd = NAN;
    int mismatch = 0;
    const auto it = rec.find(m->utime);
    if (it != rec.end()) {
      mismatch = it->second.detected != m->detected;
      det_mismatch.add(mismatch);
      if (m->detected && it->second.detected) {
        db = angleBetween(m->bearing, it->second.bearing);
        dd = m->distance - it->second.distance;
        diff_bearing.add(db);
        diff_d.add(std::abs(dd));
      }
      ++r.matched;
    }
    const double proc_ms = 1e-3 * static_cast<double>(m->processed_utime - m->utime);
    std::ostringstream s;
    s << "{\"utime\": " << m->utime << ", \"detected\": " << (m->detected ? "true" : "false")
      << ", \"reason\": \"" << m->reason << "\", \"distance_m\": " << num(m->distance, kDigits)
      << ", \"reprojection_error_px\": " << num(m->reprojection_error_px, kDigits)
      << ", \"latency_ms\": " << num(proc_ms, kDigits) << ", \"detection_mismatch\": " << mismatch
      << ", \"diff_bearing_rad\": " << num(db, kDigits)
      << ", \"diff_distance_m\": " << num(dd, kDigits) << "}";
    r.steps_json.push_back(s.str());
    ++r.steps;
  }
  std::ostringstream summary;
  summary << "frames " << r.steps << ", detected " << detected << " (matched to recorded "
          << r.matched << "); detection mismatches "
          << det_mismatch.mean() * det_mismatch.values().size() << "; bearing diff max "
          << diff_bearing.max() << " rad; |dd| max " << diff_d.max() << " m\n";
  r.summary = summary.str();
  r.max_diff = diff_bearing.max();
  return r;
}

/// Hands every input to `node` at its log time plus the input latency, after the ticks due by then;
/// returns what the node published, stamped with the time of the call that published it.
std::vector<LoggedMessage> feed(transport::Node& node, const std::vector<LoggedMessage>& inputs,
                                const ReplayTiming& timing, std::int64_t flight_id) {
  std::vector<LoggedMessage> outputs;
  std::int64_t now = 0;
  transport::CallbackPublisher record([&](const std::string& ch, const void* d, int n) {
    const auto* p = static_cast<const std::uint8_t*>(d);
    outputs.push_back({ch, now, std::vector<std::uint8_t>(p, p + n)});
  });
  transport::FlightStampingPublisher pub(record, flight_id);  // as the flight's runner stamps
  std::int64_t next_tick = timing.period_us > 0 ? timing.first_tick_utime : INT64_MAX;
  for (const auto& e : inputs) {
    const std::int64_t t = e.t + timing.input_latency_us;
    while (next_tick <= t) {
      now = next_tick;
      node.tick(next_tick, pub);
      next_tick += timing.period_us;
    }
    now = t;
    node.receive(e.channel, e.data.data(), static_cast<int>(e.data.size()), t, pub);
  }
  return outputs;
}

}  // namespace

ReplayNode replayNodeFromName(const std::string& name) {
  if (name == "controller") return ReplayNode::kController;
  if (name == "estimator") return ReplayNode::kEstimator;
  if (name == "perception") return ReplayNode::kPerception;
  throw std::invalid_argument("unknown replay node '" + name +
                              "' (controller, estimator or perception)");
}

std::string replayNodeName(ReplayNode node) {
  switch (node) {
    case ReplayNode::kController:
      return "controller";
    case ReplayNode::kEstimator:
      return "estimator";
    case ReplayNode::kPerception:
      break;
  }
  return "perception";
}

std::vector<std::string> outputChannels(ReplayNode node) {
  switch (node) {
    case ReplayNode::kController:
      return {transport::kMpcPlan, transport::kControl, transport::kReference};
    case ReplayNode::kEstimator:
      return {transport::kStateEstimate};
    case ReplayNode::kPerception:
      break;
  }
  return {transport::kTag};
}

std::unique_ptr<transport::Node> makeReplayNode(ReplayNode node, const std::string& config_path) {
  switch (node) {
    case ReplayNode::kController:
      return std::make_unique<controller::ControllerNode>(
          withModelledLatency(params::loadParams<controller::ControllerParams>(config_path)));
    case ReplayNode::kEstimator:
      return std::make_unique<estimator::EstimatorNode>(
          params::loadParams<estimator::EstimatorParams>(config_path));
    case ReplayNode::kPerception:
      break;
  }
  return std::make_unique<perception::PerceptionNode>(
      params::loadParams<perception::PerceptionParams>(config_path));
}

NodeLog readNodeLog(const std::string& path, const transport::Node& node, ReplayNode kind) {
  const auto inputs = node.inputChannels();
  const auto outputs = outputChannels(kind);
  const auto has = [](const std::vector<std::string>& v, const std::string& ch) {
    return std::find(v.begin(), v.end(), ch) != v.end();
  };
  NodeLog log;
  log.path = path;
  readLog(path, [&](const std::string& ch, std::int64_t t, const void* d, int n) {
    const auto* p = static_cast<const std::uint8_t*>(d);
    if (has(inputs, ch)) {
      log.inputs.push_back({ch, t, std::vector<std::uint8_t>(p, p + n)});
    } else if (has(outputs, ch)) {
      log.recorded[ch].push_back({ch, t, std::vector<std::uint8_t>(p, p + n)});
    }
  });
  if (log.inputs.empty())
    throw std::runtime_error("no " + replayNodeName(kind) + " inputs in " + path);
  // The log's flight: the id most of the checked inputs carry (0 for a log of one unstamped run).
  std::map<std::int64_t, std::int64_t> votes;
  for (const auto& e : log.inputs) {
    if (const auto st = transport::checkedStamp(e.channel, e.data.data(),
                                                static_cast<int>(e.data.size()))) {
      ++votes[st->flight_id];
    }
  }
  std::int64_t best = 0;
  for (const auto& [id, n] : votes) {
    if (n > best) log.flight_id = id, best = n;
  }
  const auto foreign = [&](const LoggedMessage& m) {
    const auto id = transport::peekFlightId(m.data.data(), static_cast<int>(m.data.size()));
    const bool f = id && *id != log.flight_id;
    log.foreign_messages += f ? 1 : 0;
    return f;
  };
  log.inputs.erase(std::remove_if(log.inputs.begin(), log.inputs.end(), foreign),
                   log.inputs.end());
  for (auto& [ch, msgs] : log.recorded) {
    msgs.erase(std::remove_if(msgs.begin(), msgs.end(), foreign), msgs.end());
  }
  return log;
}

ReplayTiming replayTiming(ReplayNode kind, const transport::Node& node, const NodeLog& log,
                          std::optional<std::int64_t> input_latency_us) {
  ReplayTiming timing;
  timing.period_us = node.tickPeriodUs();
  const std::int64_t t0 = log.inputs.front().t;
  timing.first_tick_utime = t0 + timing.period_us;
  const std::string periodic = periodicChannel(kind);
  const auto& recorded = recordedOn(log, periodic);
  if (timing.period_us > 0 && !periodic.empty() && !recorded.empty()) {
    std::vector<std::int64_t> times;
    for (const auto& r : recorded) times.push_back(r.t);
    timing.first_tick_utime = tickPhase(times, timing.period_us);
    while (timing.first_tick_utime <= t0) timing.first_tick_utime += timing.period_us;
  }
  if (input_latency_us) {
    timing.input_latency_us = *input_latency_us;
  } else if (kind == ReplayNode::kController) {
    timing.input_latency_us =
        controllerInputLatency(log.inputs, recordedOn(log, transport::kMpcPlan));
  }
  return timing;
}

ReplayComparison compareWithRecording(ReplayNode kind, const std::vector<LoggedMessage>& outputs,
                                      const NodeLog& log, std::int64_t input_latency_us) {
  switch (kind) {
    case ReplayNode::kController:
      return compareController(outputs, log, input_latency_us);
    case ReplayNode::kEstimator:
      return compareEstimator(outputs, log);
    case ReplayNode::kPerception:
      break;
  }
  return comparePerception(outputs, log);
}

ReplayResult replayNode(ReplayNode kind, transport::Node& node, const NodeLog& log,
                        std::optional<std::int64_t> input_latency_us) {
  if (log.inputs.empty()) {
    throw std::invalid_argument("replayNode: no " + replayNodeName(kind) + " inputs in " +
                                log.path);
  }
  ReplayResult r;
  r.timing = replayTiming(kind, node, log, input_latency_us);
  const auto wall0 = std::chrono::steady_clock::now();
  r.outputs = feed(node, log.inputs, r.timing, log.flight_id);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  r.comparison = compareWithRecording(kind, r.outputs, log, r.timing.input_latency_us);
  return r;
}

std::string replayReportJson(ReplayNode kind, const NodeLog& log, const std::string& config_path,
                             const ReplayResult& result) {
  std::ostringstream o;
  o << "{\"node\": \"" << replayNodeName(kind) << "\", \"log\": \"" << log.path
    << "\", \"config\": \"" << config_path << "\", \"inputs\": " << log.inputs.size()
    << ", \"outputs\": " << result.outputs.size() << ", \"wall_s\": " << num(result.wall_s, kDigits)
    << ", \"steps\": [";
  const auto& steps = result.comparison.steps_json;
  for (std::size_t i = 0; i < steps.size(); ++i) o << (i ? ",\n  " : "\n  ") << steps[i];
  o << "\n]}\n";
  return o.str();
}

std::string replaySummaryText(ReplayNode kind, const NodeLog& log, const ReplayResult& result) {
  return "replay " + replayNodeName(kind) + " of " + log.path + ": " +
         std::to_string(log.inputs.size()) + " inputs, " + std::to_string(result.outputs.size()) +
         " outputs in " + num(result.wall_s, kDigits) + " s\n" + result.comparison.summary;
}

}  // namespace pcvpc::runner
