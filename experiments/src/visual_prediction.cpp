#include "pcvpc/experiments/visual_prediction.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include "pcvpc/evaluation/plots.hpp"
#include "pcvpc/experiments/outputs.hpp"
#include "pcvpc/experiments/parallel_trials.hpp"
#include "pcvpc/model/bearing.hpp"
#include "pcvpc/model/interaction.hpp"
#include "pcvpc/runner/log_io.hpp"
#include "pcvpc/sim/truth_channel.hpp"
#include "pcvpc/transport/hygiene.hpp"
#include "pcvpc/truth_t.hpp"

namespace pcvpc::experiments {

using evaluation::FlightEvaluator;
using evaluation::num;
using evaluation::runGnuplot;
using evaluation::writeColumns;

using model::Quat;
using model::State;
using model::Vec2;
using model::Vec3;

model::State bearingFeatureStepConstantTwist(const model::PcvpcModel& m, const model::State& x,
                                             const model::Vec3& omega_b, double dt) {
  const model::Input u = model::packInput(0.0, omega_b);
  auto deriv = [&](const State& xs) {
    State f = m.f(xs, u);
    f.segment<3>(model::kIdxV).setZero();  // frozen body: constant camera twist
    f.segment<4>(model::kIdxQwb).setZero();
    return f;
  };
  const State k1 = deriv(x);
  const State k2 = deriv(x + 0.5 * dt * k1);
  const State k3 = deriv(x + 0.5 * dt * k2);
  const State k4 = deriv(x + dt * k3);
  State out = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  out.segment<4>(model::kIdxQcl).normalize();
  return out;
}

void bodyStateForTwist(const model::PcvpcModel& m, const Vec3& v_c, const Vec3& omega_c, Vec3* v_w,
                       Vec3* omega_b) {
  // cameraTwist at q_wb = I: ω_c = q_bc⁻¹ ω_b, v_c = q_bc⁻¹ (v_w + ω_b × p_cb).
  const Quat q_bc = m.mount().q_bc.normalized();
  *omega_b = q_bc * omega_c;
  *v_w = q_bc * v_c - omega_b->cross(m.mount().p_cb_b);
}

namespace {

/// Whether truth[i0 .. i0 + N·stride] exists, lies on a uniform grid of dt / stride and has the
/// true tag centre well in front of the camera (n_z ≥ 0.1) at every sample.
bool windowUsable(const std::vector<TruthSample>& truth, std::size_t i0, int stride,
                  const PredictionSetup& setup) {
  const int n = setup.horizon;
  if (n < 1 || stride < 1) return false;
  const std::size_t i_end = i0 + static_cast<std::size_t>(n) * static_cast<std::size_t>(stride);
  if (i_end >= truth.size()) return false;
  const std::int64_t dt_us = static_cast<std::int64_t>(std::llround(setup.dt_s * 1e6));
  if (dt_us % stride != 0) return false;
  const std::int64_t sub_us = dt_us / stride;
  for (std::size_t j = i0; j <= i_end; ++j) {
    if (truth[j].utime - truth[i0].utime != static_cast<std::int64_t>(j - i0) * sub_us)
      return false;
    if (model::bearingOf(truth[j].q_cl).z() < 0.1) return false;
  }
  return true;
}

/// Twist "truth": the mean over one interval (samples first .. first + stride) of the true camera
/// twist, trapezoid rule.
void meanTrueTwist(const model::PcvpcModel& model, const std::vector<TruthSample>& truth,
                   std::size_t first, int stride, Vec3* v_c, Vec3* w_c) {
  for (int j = 0; j <= stride; ++j) {
    const TruthSample& s = truth[first + static_cast<std::size_t>(j)];
    Vec3 a, b;
    model.cameraTwist(s.q_wb.normalized(), s.v_w, s.omega_b, &a, &b);
    const double wt = (j == 0 || j == stride) ? 0.5 / stride : 1.0 / stride;
    *v_c += wt * a;
    *w_c += wt * b;
  }
}

/// Twist "model": the body state (v_pred, q_pred) predicted over one interval with the MPC's model
/// and the true inputs of sample tk held; the twist is the mean of those at both ends. Advances
/// v_pred and q_pred.
void predictedTwist(const model::PcvpcModel& model, const TruthSample& tk, const Quat& q_cl,
                    double d, double dt, Vec3* v_pred, Quat* q_pred, Vec3* v_c, Vec3* w_c) {
  const model::Input u = model::packInput(tk.thrust_m_s2, tk.omega_b);
  const State xb = model::packState(*v_pred, *q_pred, q_cl, std::max(d, 1e-3));
  const model::StateView next = model::unpackState(model.step(xb, u, dt));
  Vec3 a0, b0, a1, b1;
  model.cameraTwist(*q_pred, *v_pred, tk.omega_b, &a0, &b0);
  model.cameraTwist(next.q_wb, next.v_w, tk.omega_b, &a1, &b1);
  *v_c = 0.5 * (a0 + a1);
  *w_c = 0.5 * (b0 + b1);
  *v_pred = next.v_w;
  *q_pred = next.q_wb.normalized();
}

}  // namespace

bool predictWindow(const std::vector<TruthSample>& truth, std::size_t i0, int stride,
                   const PredictionSetup& setup, const model::PcvpcModel& model,
                   WindowPrediction* out) {
  const int n = setup.horizon;
  if (!windowUsable(truth, i0, stride, setup)) return false;
  WindowPrediction& w = *out;
  w = WindowPrediction();
  w.start_index = i0;
  w.mission_time_s = truth[i0].mission_time_s;
  const auto nodes = static_cast<std::size_t>(n + 1);
  for (auto* v :
       {&w.s_true, &w.s_bearing, &w.s_homogeneous, &w.sv_true, &w.sv_bearing, &w.sv_homogeneous}) {
    v->resize(nodes);
  }
  for (auto* v : {&w.d_true, &w.d_bearing, &w.d_homogeneous}) v->resize(nodes);

  const TruthSample& t0 = truth[i0];
  const double scale = 1.0 + setup.depth_error;
  // Bearing-vector state (only q_cl, d are used) and homogeneous state h = (x, y, Z).
  Quat q_cl = t0.q_cl.normalized();
  double d = t0.d * scale;
  const Vec3 n0 = model::bearingOf(q_cl);
  Vec3 h(n0.x() / n0.z(), n0.y() / n0.z(), t0.d * n0.z() * scale);
  // Body prediction (twist "model").
  Vec3 v_pred = t0.v_w;
  Quat q_pred = t0.q_wb.normalized();

  for (int k = 0; k <= n; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    const TruthSample& tk = truth[i0 + ks * static_cast<std::size_t>(stride)];
    w.s_true[ks] = model::homogeneous(model::bearingOf(tk.q_cl));
    w.sv_true[ks] = model.compensatedImage(tk.q_wb, tk.q_cl);
    w.d_true[ks] = tk.d;
    const Quat q_used = setup.twist == TwistSource::kTruth ? tk.q_wb.normalized() : q_pred;
    w.s_bearing[ks] = model::homogeneous(model::bearingOf(q_cl));
    w.sv_bearing[ks] = model.compensatedImage(q_used, q_cl);
    w.d_bearing[ks] = d;
    w.s_homogeneous[ks] = h.head<2>();
    w.sv_homogeneous[ks] = model.compensatedImage(q_used, model::bearingQuatFromImage(h.head<2>()));
    w.d_homogeneous[ks] = h.z() * std::sqrt(1.0 + h.x() * h.x() + h.y() * h.y());
    if (k == n) break;

    // The constant twist of interval k.
    Vec3 v_c = Vec3::Zero(), w_c = Vec3::Zero();
    if (setup.twist == TwistSource::kTruth) {
      meanTrueTwist(model, truth, i0 + ks * static_cast<std::size_t>(stride), stride, &v_c, &w_c);
    } else {
      predictedTwist(model, tk, q_cl, d, setup.dt_s, &v_pred, &q_pred, &v_c, &w_c);
    }
    // Both feature models with that twist.
    Vec3 v_w_twist, omega_b_twist;
    bodyStateForTwist(model, v_c, w_c, &v_w_twist, &omega_b_twist);
    const State xs = model::packState(v_w_twist, Quat::Identity(), q_cl, d);
    const model::StateView nb =
        model::unpackState(bearingFeatureStepConstantTwist(model, xs, omega_b_twist, setup.dt_s));
    q_cl = nb.q_cl;
    d = nb.d;
    h = model::homogeneousFeatureStep(h, v_c, w_c, setup.dt_s);
  }
  for (std::size_t k = 0; k < nodes; ++k) {
    if (!w.s_bearing[k].allFinite() || !w.s_homogeneous[k].allFinite() ||
        !w.sv_homogeneous[k].allFinite() || !std::isfinite(w.d_homogeneous[k]) ||
        !std::isfinite(w.d_bearing[k]) || h.z() <= 0.0) {
      w.finite = false;
    }
  }
  return true;
}

// ------------------------------------------------------------------------------------------------
// The experiment.
namespace {

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double rank = std::ceil(p / 100.0 * static_cast<double>(v.size()));
  const auto idx =
      static_cast<std::size_t>(std::clamp(rank, 1.0, static_cast<double>(v.size()))) - 1;
  return v[idx];
}

double mean(const std::vector<double>& v) {
  if (v.empty()) return NAN;
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double maxOf(const std::vector<double>& v) {
  return v.empty() ? NAN : *std::max_element(v.begin(), v.end());
}

const char* twistName(TwistSource t) { return t == TwistSource::kTruth ? "truth" : "model"; }
const char* modelName(bool bearing) { return bearing ? "bearing" : "homogeneous"; }

const std::vector<double> kDepthNoises = {0.0, 0.05, 0.10};
const TwistSource kTwists[] = {TwistSource::kTruth, TwistSource::kModel};

/// Errors of one configuration (twist × noise × model), per horizon node, over windows.
struct Series {
  TwistSource twist = TwistSource::kTruth;
  double noise = 0;
  bool bearing = true;
  int windows = 0, finite = 0;
  std::vector<std::vector<double>> err;  // [k][window] image error norm [-]
  std::vector<double> dist_err_end;      // |d_pred − d_true| at k = N [m]
  double max_model_diff = 0;             // max over windows, k of |s_bearing − s_homogeneous| [-]
};

/// What was found over every window of every flight.
struct Study {
  int horizon = 20;
  double dt = 0.05;  ///< [s]
  std::vector<Series> series;
  std::vector<WindowPrediction> fig_model0, fig_truth10;  ///< windows kept for the image figure
  std::vector<std::vector<double>> full_track_v;  ///< whole first flight in the virtual camera
  int windows = 0;
  Series& of(TwistSource tw, double nz, bool bearing) {
    for (auto& s : series) {
      if (s.twist == tw && s.noise == nz && s.bearing == bearing) return s;
    }
    throw std::logic_error("series");
  }
};

// --- Trials: what to fly -------------------------------------------------------------------------

/// `flights` quarter circles at `speed`, each recording every message to a log in the data
/// directory (read back for SIM_TRUTH, then removed).
std::vector<runner::TrialConfig> predictionFlights(const ExperimentOptions& opt, double speed,
                                                   int flights, const OutputDirs& dirs) {
  std::vector<runner::TrialConfig> cfgs;
  const sim::Scenario arc = sweptScenario(opt, "quarter_circle");
  const runner::StackParams stack = opt.stackFor(arc);
  const runner::Mission mission =
      runner::missionFor(arc.atSpeed(speed, 1), stack.controller.camera_mount);
  for (int k = 0; k < flights; ++k) {
    runner::TrialConfig c;
    c.stack = stack;
    // Truth at up to 1 kHz (the physics grid) so that the interval mean of the true twist is exact
    // to the physics step; SIM_TRUTH feeds no flight node, so the flight itself is unchanged.
    c.stack.sim.sensors.truth_hz =
        std::max(c.stack.sim.sensors.truth_hz,
                 std::min(1000.0, static_cast<double>(c.stack.sim.physics_hz)));
    c.mission = mission;
    if (opt.quick) c.mission.scenario.duration_s = std::min(c.mission.scenario.duration_s, 5.0);
    c.seed = opt.seed + static_cast<std::uint64_t>(k);
    c.log_path = dirs.datum("flight_" + std::to_string(k) + ".lcmlog");
    cfgs.push_back(c);
  }
  return cfgs;
}

/// SIM_TRUTH of one flight from its log (which is then removed), with the mission clock from the
/// evaluator's track (same SIM_TRUTH samples, same order).
std::vector<TruthSample> readTruth(const std::string& log_path, double mass_kg,
                                   const FlightEvaluator& evaluator) {
  std::vector<TruthSample> tr;
  transport::InputCounters counters;
  try {
    runner::readLog(log_path,
                    [&](const std::string& ch, std::int64_t t, const void* data, int size) {
                      if (ch != sim::kSimTruth) return;
                      const auto m = transport::decodeChecked<truth_t>(data, size, t, &counters);
                      if (!m) return;
                      TruthSample s;
                      s.utime = m->utime;
                      s.v_w = Vec3(m->v_w[0], m->v_w[1], m->v_w[2]);
                      s.q_wb = model::fromWxyz(m->q_wb).normalized();
                      s.omega_b = Vec3(m->omega_b[0], m->omega_b[1], m->omega_b[2]);
                      s.q_cl = model::fromWxyz(m->q_cl).normalized();
                      s.d = m->d_true;
                      s.thrust_m_s2 = (m->motor_thrust_n[0] + m->motor_thrust_n[1] +
                                       m->motor_thrust_n[2] + m->motor_thrust_n[3]) /
                                      mass_kg;
                      s.mission_time_s = NAN;
                      tr.push_back(s);
                    });
  } catch (const std::exception& e) {
    std::cerr << "visual-prediction: " << e.what() << std::endl;
  }
  std::error_code ec;
  std::filesystem::remove(log_path, ec);
  const auto& track = evaluator.track();
  if (track.size() == tr.size()) {
    for (std::size_t i = 0; i < tr.size(); ++i) tr[i].mission_time_s = track[i].mission_time_s;
  }
  return tr;
}

// --- Summary: how the predictions compare -------------------------------------------------------

/// Adds one window of one (twist, noise) setup to both models' series and windows.csv.
void addWindow(Study& st, const WindowPrediction& w, TwistSource tw, double nz,
               const PredictionSetup& setup, int flight, int window, std::ostream& wcsv) {
  const int horizon = st.horizon;
  double diff = 0;
  for (std::size_t k = 0; k < w.s_bearing.size(); ++k) {
    diff = std::max(diff, (w.s_bearing[k] - w.s_homogeneous[k]).norm());
  }
  for (bool bearing : {true, false}) {
    Series& s = st.of(tw, nz, bearing);
    ++s.windows;
    if (!w.finite) continue;
    ++s.finite;
    s.max_model_diff = std::max(s.max_model_diff, diff);
    const auto& sp = bearing ? w.s_bearing : w.s_homogeneous;
    const auto& dp = bearing ? w.d_bearing : w.d_homogeneous;
    for (int k = 0; k <= horizon; ++k) {
      const auto ks = static_cast<std::size_t>(k);
      s.err[ks].push_back((sp[ks] - w.s_true[ks]).norm());
    }
    const auto kn = static_cast<std::size_t>(horizon);
    s.dist_err_end.push_back(std::abs(dp[kn] - w.d_true[kn]));
    auto e_at = [&](int k) {
      const auto kk = static_cast<std::size_t>(std::min(k, horizon));
      return (sp[kk] - w.s_true[kk]).norm();
    };
    wcsv << flight << "," << window << "," << w.mission_time_s << "," << twistName(tw) << ","
         << 100 * nz << "," << setup.depth_error << "," << modelName(bearing) << ","
         << (w.finite ? 1 : 0) << "," << e_at(5) << "," << e_at(10) << "," << e_at(horizon) << ","
         << s.dist_err_end.back() << "\n";
  }
}

/// Every window of one flight (one every dt of mission time), all setups; returns the number of
/// windows that had at least one usable prediction.
int evaluateFlight(Study& st, const std::vector<TruthSample>& tr, int flight,
                   const model::PcvpcModel& model, std::mt19937_64& rng, std::ostream& wcsv) {
  if (tr.size() < 2) return 0;
  const std::int64_t sub_us = tr[1].utime - tr[0].utime;
  const int stride =
      sub_us > 0 ? static_cast<int>(std::llround(st.dt * 1e6 / static_cast<double>(sub_us))) : 0;
  if (stride < 1) return 0;
  if (flight == 0) {
    for (const auto& s : tr) {
      if (!std::isfinite(s.mission_time_s)) continue;
      const Vec2 sv = model.compensatedImage(s.q_wb, s.q_cl);
      st.full_track_v.push_back({s.mission_time_s, sv.x(), sv.y()});
    }
  }
  int wi = 0;
  for (std::size_t i0 = 0; i0 < tr.size(); i0 += static_cast<std::size_t>(stride)) {
    if (!std::isfinite(tr[i0].mission_time_s)) continue;
    const double sign = (rng() & 1u) ? 1.0 : -1.0;
    bool any = false;
    for (TwistSource tw : kTwists) {
      for (double nz : kDepthNoises) {
        PredictionSetup setup;
        setup.horizon = st.horizon;
        setup.dt_s = st.dt;
        setup.twist = tw;
        setup.depth_error = sign * nz;
        WindowPrediction w;
        if (!predictWindow(tr, i0, stride, setup, model, &w)) continue;
        any = true;
        addWindow(st, w, tw, nz, setup, flight, wi, wcsv);
        if (flight == 0 && tw == TwistSource::kModel && nz == 0.0) st.fig_model0.push_back(w);
        if (flight == 0 && tw == TwistSource::kTruth && nz == 0.10) st.fig_truth10.push_back(w);
      }
    }
    if (any) ++wi;
  }
  return wi;
}

Study evaluateFlights(const ExperimentOptions& opt,
                      const std::vector<std::vector<TruthSample>>& truths, const OutputDirs& dirs) {
  Study st;
  st.dt = opt.stack.controller.ocp.dt_s;
  st.horizon = opt.stack.controller.ocp.horizon;
  for (TwistSource tw : kTwists) {
    for (double nz : kDepthNoises) {
      for (bool bearing : {true, false}) {
        Series s;
        s.twist = tw;
        s.noise = nz;
        s.bearing = bearing;
        s.err.resize(static_cast<std::size_t>(st.horizon + 1));
        st.series.push_back(s);
      }
    }
  }
  const model::PcvpcModel model(opt.stack.controller.camera_mount);
  std::ofstream wcsv(dirs.datum("windows.csv"));
  wcsv << "flight,window,mission_time_s,twist,depth_noise_percent,depth_error,model,finite,err_k5,"
          "err_k10,err_k"
       << st.horizon << ",dist_err_k" << st.horizon << "_m\n";
  std::mt19937_64 rng(opt.seed);
  for (std::size_t f = 0; f < truths.size(); ++f)
    st.windows += evaluateFlight(st, truths[f], static_cast<int>(f), model, rng, wcsv);
  return st;
}

std::string errFileName(TwistSource tw, bool bearing, double nz) {
  return std::string("err_") + twistName(tw) + "_" + modelName(bearing) + "_n" + num(100 * nz) +
         ".dat";
}

/// error_vs_step.csv and one err_<twist>_<model>_n<noise>.dat per series (the figures' data).
void writeErrorVsStep(const OutputDirs& dirs, const Study& st) {
  std::ofstream c(dirs.datum("error_vs_step.csv"));
  c << "twist,model,depth_noise_percent,step,t_s,windows,mean,p50,p95,max\n";
  for (const auto& s : st.series) {
    std::vector<std::vector<double>> cols;
    for (int k = 0; k <= st.horizon; ++k) {
      const auto& e = s.err[static_cast<std::size_t>(k)];
      c << twistName(s.twist) << "," << modelName(s.bearing) << "," << 100 * s.noise << "," << k
        << "," << k * st.dt << "," << e.size() << "," << mean(e) << "," << percentile(e, 50) << ","
        << percentile(e, 95) << "," << maxOf(e) << "\n";
      cols.push_back(
          {static_cast<double>(k), k * st.dt, mean(e), percentile(e, 50), percentile(e, 95)});
    }
    writeColumns(dirs.datum(errFileName(s.twist, s.bearing, s.noise)),
                 "step t_s mean p50 p95 (image error norm, normalised units)", cols);
  }
}

/// Statistics of one series at the nodes the table shows.
struct SeriesStats {
  double m_mid, m_half, m_end, p95, max, dist_err;
};

SeriesStats statsOf(const Series& s, int k_mid, int k_half, int horizon) {
  const auto& e_end = s.err[static_cast<std::size_t>(horizon)];
  return {mean(s.err[static_cast<std::size_t>(k_mid)]),
          mean(s.err[static_cast<std::size_t>(k_half)]),
          mean(e_end),
          percentile(e_end, 95),
          maxOf(e_end),
          mean(s.dist_err_end)};
}

/// The rows as summary.json text and as the Markdown table of summary.md.
void formatRows(const Study& st, double speed, double fx, std::string* json, std::string* md) {
  const int horizon = st.horizon;
  const int k_mid = std::min(5, horizon), k_half = std::min(10, horizon);
  std::ostringstream rows_json, md_rows;
  md_rows << "| twist | model | depth_noise_percent | trials | successes | err_mean_k" << k_mid
          << " | err_mean_k" << k_half << " | err_mean_k" << horizon << " | err_p95_k" << horizon
          << " | err_max_k" << horizon << " | err_mean_k" << horizon << "_px | dist_err_mean_k"
          << horizon << "_m | max_diff_bearing_homogeneous |\n|"
          << std::string("---|---|---|---|---|---|---|---|---|---|---|---|---|") << "\n";
  bool first = true;
  for (const auto& s : st.series) {
    const SeriesStats x = statsOf(s, k_mid, k_half, horizon);
    rows_json << (first ? "\n  " : ",\n  ") << "{\"twist\": \"" << twistName(s.twist)
              << "\", \"model\": \"" << modelName(s.bearing)
              << "\", \"depth_noise_percent\": " << num(100 * s.noise)
              << ", \"trials\": " << s.windows << ", \"successes\": " << s.finite
              << ", \"speed_mps\": " << num(speed) << ", \"err_mean_k" << k_mid
              << "\": " << num(x.m_mid) << ", \"err_mean_k" << k_half << "\": " << num(x.m_half)
              << ", \"err_mean_k" << horizon << "\": " << num(x.m_end) << ", \"err_p95_k" << horizon
              << "\": " << num(x.p95) << ", \"err_max_k" << horizon << "\": " << num(x.max)
              << ", \"err_mean_k" << horizon << "_px\": " << num(x.m_end * fx)
              << ", \"dist_err_mean_k" << horizon << "_m\": " << num(x.dist_err)
              << ", \"max_diff_bearing_homogeneous\": " << num(s.max_model_diff) << "}";
    first = false;
    md_rows << "| " << twistName(s.twist) << " | " << modelName(s.bearing) << " | "
            << num(100 * s.noise) << " | " << s.windows << " | " << s.finite << " | "
            << num(x.m_mid) << " | " << num(x.m_half) << " | " << num(x.m_end) << " | "
            << num(x.p95) << " | " << num(x.max) << " | " << num(x.m_end * fx, 3) << " | "
            << num(x.dist_err) << " | " << num(s.max_model_diff, 3) << " |\n";
  }
  *json = rows_json.str();
  *md = md_rows.str();
}

/// What the summary needs besides the study.
struct RunInfo {
  double speed = 0, wall_s = 0, truth_hz = 0, fx = 0;
  int jobs = 1, flights = 0, flights_ok = 0;
  std::string failures;  ///< "; failure: <reason>" per failed flight
};

void writePredictionSummary(const OutputDirs& dirs, const Study& st, const RunInfo& r,
                            const ExperimentOptions& opt) {
  std::string rows_json, md_rows;
  formatRows(st, r.speed, r.fx, &rows_json, &md_rows);
  std::ofstream j(dirs.figure("summary.json"));
  j << "{\"experiment\": \"visual-prediction\", \"wall_time_s\": " << num(r.wall_s)
    << ", \"jobs\": " << r.jobs << ", \"seed\": " << opt.seed
    << ", \"quick\": " << (opt.quick ? "true" : "false") << ", \"speed_mps\": " << num(r.speed)
    << ", \"flights\": " << r.flights << ", \"flights_succeeded\": " << r.flights_ok
    << ", \"horizon\": " << st.horizon << ", \"dt_s\": " << st.dt << ", \"windows\": " << st.windows
    << ", \"rows\": [" << rows_json << "\n]}\n";
  std::ofstream m(dirs.figure("summary.md"));
  m << "# Visual prediction: bearing vector vs homogeneous coordinates (Fig. 7)\n\n";
  m << "Flight: quarter circle at " << num(r.speed) << " m/s, full stack on the lockstep runner ("
    << r.flights_ok << "/" << r.flights << " flights succeeded" << r.failures
    << "; SIM_TRUTH recorded at " << r.truth_hz << " Hz). " << st.windows
    << " prediction windows, one every " << st.dt << " s of mission time, each N = " << st.horizon
    << " steps of dt = " << st.dt
    << " s from the TRUE state at its start. Error: |s_pred − s_true| in normalised "
       "image coordinates of the real camera (× fx = "
    << r.fx << " px for pixels); distance error at the last node.\n\n";
  m << md_rows << "\n";
  m << "trials = windows evaluated, successes = windows whose prediction stayed finite. "
       "max_diff_bearing_homogeneous: largest |s_bearing − s_homogeneous| over all windows and "
       "nodes of that "
       "configuration (the two models are exact reparametrisations of the same point kinematics, "
       "so with the same "
       "twist they differ only by integration error; a relative error e on Z equals a relative "
       "error e on d since "
       "Z = d·n_z).\n\n"
       "twist truth: both models are driven by the same piecewise-constant camera twist, the "
       "interval mean of the "
       "true twist — this isolates the image parametrisation. twist model: the twist of the body "
       "state predicted "
       "with the MPC's rigid-body model (true initial state, true thrust and body rate held over "
       "each interval), "
       "also the same for both models. Depth noise: initial Z and d both × (1 ± σ), random sign "
       "per window, "
       "paired between the models.\n\n";
  m << "Wall time " << num(r.wall_s) << " s on " << r.jobs << " parallel jobs (seed " << opt.seed
    << ").\n";
}

// --- Figures ------------------------------------------------------------------------------------

/// Fig. 7b: error norm vs horizon step, exact depth (error_vs_step.png), and with depth noise
/// (error_vs_step_depth_noise.png).
void plotErrorVsStep(const OutputDirs& dirs, double speed, double dt) {
  auto err = [&](TwistSource tw, bool bearing, double nz) {
    return dirs.datum(errFileName(tw, bearing, nz));
  };
  const std::string axes = "set xlabel 'horizon step k (dt = " + num(dt) +
                           " s)'\nset ylabel 'mean |s_{pred} - s_{true}| [-] (normalised image "
                           "units)'\nset logscale y\nset format y '10^{%L}'\nset key left top\n";
  runGnuplot(
      dirs.datum("error_vs_step.gp"),
      std::string(kGnuplotHead) + "set output '" + dirs.figure("error_vs_step.png") +
          "'\nset title 'Prediction error over the horizon (" + num(speed) +
          " m/s quarter circle, exact depth)'\n" + axes + "plot '" +
          err(TwistSource::kTruth, true, 0) +
          "' u 1:3 w lp lw 2 pt 7 lc rgb 'red' t 'bearing vector, true twist', '" +
          err(TwistSource::kTruth, false, 0) +
          "' u 1:3 w lp lw 2 pt 5 dt 2 lc rgb 'dark-green' t 'homogeneous, true twist', '" +
          err(TwistSource::kModel, true, 0) +
          "' u 1:3 w lp lw 2 pt 6 lc rgb 'orange-red' t 'bearing vector, model twist', '" +
          err(TwistSource::kModel, false, 0) +
          "' u 1:3 w lp lw 2 pt 4 dt 2 lc rgb 'forest-green' t 'homogeneous, model twist'\n");
  runGnuplot(dirs.datum("error_vs_step_depth_noise.gp"),
             std::string(kGnuplotHead) + "set output '" +
                 dirs.figure("error_vs_step_depth_noise.png") +
                 "'\nset title 'Prediction error with a depth / distance error at the start (true "
                 "twist)'\n" +
                 axes + "plot '" + err(TwistSource::kTruth, true, 0) +
                 "' u 1:3 w l lw 2 lc rgb 'red' t 'bearing, exact d', '" +
                 err(TwistSource::kTruth, false, 0) +
                 "' u 1:3 w l lw 2 dt 2 lc rgb 'dark-green' t 'homogeneous, exact Z', '" +
                 err(TwistSource::kTruth, true, 0.05) +
                 "' u 1:3 w lp lw 2 pt 7 lc rgb 'red' t 'bearing, d ±5 %', '" +
                 err(TwistSource::kTruth, false, 0.05) +
                 "' u 1:3 w lp lw 2 pt 5 dt 2 lc rgb 'dark-green' t 'homogeneous, Z ±5 %', '" +
                 err(TwistSource::kTruth, true, 0.10) +
                 "' u 1:3 w lp lw 2 pt 9 lc rgb 'dark-red' t 'bearing, d ±10 %', '" +
                 err(TwistSource::kTruth, false, 0.10) +
                 "' u 1:3 w lp lw 2 pt 11 dt 2 lc rgb 'forest-green' t 'homogeneous, Z ±10 %'\n");
}

/// Up to four evenly spread windows: true and predicted tracks in the virtual camera.
void writePredictedTracks(const std::string& path, const std::vector<WindowPrediction>& ws,
                          double dt) {
  std::ofstream f(path);
  f << "# window k t_s sv_true_x sv_true_y sv_bearing_x sv_bearing_y sv_homogeneous_x "
       "sv_homogeneous_y\n";
  f.precision(7);
  const std::size_t shown = 4;
  for (std::size_t i = 0; i < shown && !ws.empty(); ++i) {
    const std::size_t wi = ws.size() == 1 ? 0 : i * (ws.size() - 1) / (shown - 1);
    if (i > 0 && wi == (i - 1) * (ws.size() - 1) / (shown - 1)) continue;
    const auto& w = ws[wi];
    for (std::size_t k = 0; k < w.sv_true.size(); ++k) {
      f << wi << " " << k << " " << w.mission_time_s + static_cast<double>(k) * dt << " "
        << w.sv_true[k].x() << " " << w.sv_true[k].y() << " " << w.sv_bearing[k].x() << " "
        << w.sv_bearing[k].y() << " " << w.sv_homogeneous[k].x() << " " << w.sv_homogeneous[k].y()
        << "\n";
    }
    f << "\n\n";
  }
}

/// gnuplot plot command of one panel of prediction_image.png.
std::string predictionPanel(const std::string& title, const std::string& whole,
                            const std::string& tracks) {
  return "set title '" + title + "'\nplot '" + whole +
         "' u 2:3 w l lc rgb 'gray70' t 'whole flight', '" + tracks +
         "' u 4:5 w l lw 3 lc rgb 'black' t 'actual', '' u 6:7 w l lw 3 lc rgb 'red' t 'bearing "
         "vector', '' u 8:9 w l lw 2 dt 2 lc rgb 'dark-green' t 'homogeneous (dashed, on top)', "
         "'' u 4:5 every ::0::0 w p pt 7 ps 1.5 lc rgb 'black' t 'start'\n";
}

/// Fig. 7a: a few predicted tracks vs the actual one, rotation-compensated image.
void plotPredictionImage(const OutputDirs& dirs, const Study& st, double speed) {
  const std::string model0 = dirs.datum("prediction_tracks_model_n0.dat");
  const std::string truth10 = dirs.datum("prediction_tracks_truth_n10.dat");
  const std::string whole = dirs.datum("actual_track_virtual.dat");
  writePredictedTracks(model0, st.fig_model0, st.dt);
  writePredictedTracks(truth10, st.fig_truth10, st.dt);
  writeColumns(whole, "mission_time_s sv_x sv_y", st.full_track_v);
  const std::string panel =
      "set xlabel 's_x in the virtual camera [-]'\nset ylabel 's_y in the virtual camera [-] "
      "(down)'\n"
      "set yrange [*:*] reverse\nset key outside bottom center horizontal\n";
  runGnuplot(dirs.datum("prediction_image.gp"),
             "set terminal pngcairo size 1400,640 font 'Sans,11'\nset grid\nset output '" +
                 dirs.figure("prediction_image.png") +
                 "'\nset multiplot layout 1,2 title 'Predicted vs actual feature tracks over 1 s "
                 "horizons (" +
                 num(speed) + " m/s), rotation-compensated image'\n" + panel +
                 predictionPanel("(a) model twist, exact depth", whole, model0) +
                 predictionPanel("(b) true twist, depth/distance ±10 %", whole, truth10) +
                 "unset multiplot\n");
}

/// A truth sample as one row of kept numbers (a shard stores them), and back. utime is exact as
/// a double (flights are far shorter than 2^53 us).
std::vector<double> truthRow(const TruthSample& s) {
  return {static_cast<double>(s.utime),
          s.v_w.x(),
          s.v_w.y(),
          s.v_w.z(),
          s.q_wb.w(),
          s.q_wb.x(),
          s.q_wb.y(),
          s.q_wb.z(),
          s.omega_b.x(),
          s.omega_b.y(),
          s.omega_b.z(),
          s.q_cl.w(),
          s.q_cl.x(),
          s.q_cl.y(),
          s.q_cl.z(),
          s.d,
          s.thrust_m_s2,
          s.mission_time_s};
}

TruthSample truthOfRow(const std::vector<double>& r) {
  if (r.size() != 18) throw std::invalid_argument("visual-prediction: a kept truth row of 18");
  TruthSample s;
  s.utime = static_cast<std::int64_t>(r[0]);
  s.v_w = Vec3(r[1], r[2], r[3]);
  s.q_wb = model::Quat(r[4], r[5], r[6], r[7]);
  s.omega_b = Vec3(r[8], r[9], r[10]);
  s.q_cl = model::Quat(r[11], r[12], r[13], r[14]);
  s.d = r[15];
  s.thrust_m_s2 = r[16];
  s.mission_time_s = r[17];
  return s;
}

/// The report: the study over every flight's truth, its summary and figures.
int report(const ExperimentOptions& opt, const OutputDirs& dirs, RunInfo r,
           const CampaignResults& res) {
  std::vector<std::vector<TruthSample>> truths;
  for (const KeptData& kept : res.kept) {
    truths.emplace_back();
    for (const auto& row : kept) truths.back().push_back(truthOfRow(row));
  }
  const Study st = evaluateFlights(opt, truths, dirs);
  writeErrorVsStep(dirs, st);
  r.wall_s = res.wall_s;
  r.jobs = res.jobs;
  for (const auto& o : res.outcomes) {
    r.flights_ok += o.summary.success ? 1 : 0;
    if (!o.summary.success) r.failures += "; failure: " + o.summary.reason;
  }
  writePredictionSummary(dirs, st, r, opt);
  plotErrorVsStep(dirs, r.speed, st.dt);
  plotPredictionImage(dirs, st, r.speed);
  return st.windows > 0 ? 0 : 1;
}

}  // namespace

Campaign visualPredictionCampaign(const ExperimentOptions& opt) {
  const OutputDirs dirs = OutputDirs::of(opt);
  RunInfo r;
  r.speed = opt.speeds.empty() ? 9.0 : opt.speeds.front();
  r.flights = opt.trials > 0 ? opt.trials : 1;
  r.fx = opt.stack.sim.camera.fx_px;
  const auto cfgs = std::make_shared<const std::vector<runner::TrialConfig>>(
      predictionFlights(opt, r.speed, r.flights, dirs));
  r.truth_hz = cfgs->front().stack.sim.sensors.truth_hz;
  const double mass_kg = opt.stack.sim.vehicle.mass_kg;
  Campaign c;
  c.size = cfgs->size();
  c.trial = [cfgs](std::size_t i) { return (*cfgs)[i]; };
  c.keep = [mass_kg](std::size_t, const runner::TrialConfig& config,
                     const runner::TrialOutcome& outcome) {
    KeptData rows;
    for (const TruthSample& s : readTruth(config.log_path, mass_kg, *outcome.evaluator))
      rows.push_back(truthRow(s));
    return rows;
  };
  c.report = [opt, dirs, r](const CampaignResults& res) { return report(opt, dirs, r, res); };
  return c;
}

}  // namespace pcvpc::experiments
