#include "pcvpc/runner/visual_prediction.hpp"
#include "pcvpc/runner/report.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <random>
#include <sstream>
#include <string>

#include "pcvpc/model/bearing.hpp"
#include "pcvpc/model/interaction.hpp"
#include "pcvpc/runner/experiment.hpp"
#include "pcvpc/runner/log_io.hpp"
#include "pcvpc/runner/plots.hpp"
#include "pcvpc/sim/truth_channel.hpp"
#include "pcvpc/transport/hygiene.hpp"
#include "pcvpc/truth_t.hpp"

namespace pcvpc::runner {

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

bool predictWindow(const std::vector<TruthSample>& truth, std::size_t i0, int stride,
                   const PredictionSetup& setup, const model::PcvpcModel& model,
                   WindowPrediction* out) {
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

  auto twistOf = [&](const Quat& q_wb, const Vec3& v_w, const Vec3& omega_b, Vec3* v_c, Vec3* w_c) {
    model.cameraTwist(q_wb, v_w, omega_b, v_c, w_c);
  };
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
      for (int j = 0; j <= stride; ++j) {
        const TruthSample& s =
            truth[i0 + ks * static_cast<std::size_t>(stride) + static_cast<std::size_t>(j)];
        Vec3 a, b;
        twistOf(s.q_wb.normalized(), s.v_w, s.omega_b, &a, &b);
        const double wt = (j == 0 || j == stride) ? 0.5 / stride : 1.0 / stride;
        v_c += wt * a;
        w_c += wt * b;
      }
    } else {
      const model::Input u = model::packInput(tk.thrust_m_s2, tk.omega_b);
      const State xb = model::packState(v_pred, q_pred, q_cl, std::max(d, 1e-3));
      const model::StateView next = model::unpackState(model.step(xb, u, setup.dt_s));
      Vec3 a0, b0, a1, b1;
      twistOf(q_pred, v_pred, tk.omega_b, &a0, &b0);
      twistOf(next.q_wb, next.v_w, tk.omega_b, &a1, &b1);
      v_c = 0.5 * (a0 + a1);
      w_c = 0.5 * (b0 + b1);
      v_pred = next.v_w;
      q_pred = next.q_wb.normalized();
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

const char* twistName(TwistSource t) { return t == TwistSource::kTruth ? "truth" : "model"; }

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

const char* kHead = "set terminal pngcairo size 1000,760 font 'Sans,11'\nset grid\n";

}  // namespace

int visualPredictionExperiment(const ExperimentOptions& opt, int jobs) {
  const double speed = opt.speeds.empty() ? 9.0 : opt.speeds.front();
  const int flights = opt.trials > 0 ? opt.trials : 1;
  const std::string dir = opt.out_dir;
  const auto t_start = std::chrono::steady_clock::now();

  std::vector<TrialConfig> cfgs;
  for (int k = 0; k < flights; ++k) {
    TrialConfig c;
    c.stack = opt.stack;
    // Truth at up to 1 kHz (the physics grid) so that the interval mean of the true twist is exact
    // to the physics step; SIM_TRUTH feeds no flight node, so the flight itself is unchanged.
    c.stack.sim.sensors.truth_hz =
        std::max(c.stack.sim.sensors.truth_hz,
                 std::min(1000.0, static_cast<double>(c.stack.sim.physics_hz)));
    c.mission = makeMission("quarter_circle", speed, 1, c.stack.controller.camera_mount);
    if (opt.quick) c.mission.scenario.duration_s = std::min(c.mission.scenario.duration_s, 5.0);
    c.seed = opt.seed + static_cast<std::uint64_t>(k);
    c.log_path =
        dir + "/flight_" + std::to_string(k) + ".lcmlog";  // read back for SIM_TRUTH, then removed
    cfgs.push_back(c);
  }
  const std::vector<TrialOutcome> out = runTrials(cfgs, jobs, "visual-prediction");

  // Truth of every flight.
  const double mass = opt.stack.sim.vehicle.mass_kg;
  std::vector<std::vector<TruthSample>> truths(static_cast<std::size_t>(flights));
  for (int f = 0; f < flights; ++f) {
    auto& tr = truths[static_cast<std::size_t>(f)];
    transport::InputCounters counters;
    try {
      readLog(cfgs[static_cast<std::size_t>(f)].log_path,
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
                                mass;
                s.mission_time_s = NAN;
                tr.push_back(s);
              });
    } catch (const std::exception& e) {
      std::cerr << "visual-prediction: " << e.what() << std::endl;
    }
    std::error_code ec;
    std::filesystem::remove(cfgs[static_cast<std::size_t>(f)].log_path, ec);
    // Mission clock from the evaluator's track (same SIM_TRUTH samples, same order).
    const auto& track = out[static_cast<std::size_t>(f)].evaluator->track();
    if (track.size() == tr.size()) {
      for (std::size_t i = 0; i < tr.size(); ++i) tr[i].mission_time_s = track[i].mission_time_s;
    }
  }

  const model::PcvpcModel model(opt.stack.controller.camera_mount);
  const double dt = opt.stack.controller.ocp.dt_s;
  const int horizon = opt.stack.controller.ocp.horizon;
  const std::vector<double> noises = {0.0, 0.05, 0.10};
  const TwistSource twists[] = {TwistSource::kTruth, TwistSource::kModel};

  std::vector<Series> series;
  for (TwistSource tw : twists) {
    for (double nz : noises) {
      for (bool bearing : {true, false}) {
        Series s;
        s.twist = tw;
        s.noise = nz;
        s.bearing = bearing;
        s.err.resize(static_cast<std::size_t>(horizon + 1));
        series.push_back(s);
      }
    }
  }
  auto seriesOf = [&](TwistSource tw, double nz, bool bearing) -> Series& {
    for (auto& s : series) {
      if (s.twist == tw && s.noise == nz && s.bearing == bearing) return s;
    }
    throw std::logic_error("series");
  };

  std::ofstream wcsv(dir + "/windows.csv");
  wcsv << "flight,window,mission_time_s,twist,depth_noise_percent,depth_error,model,finite,err_k5,"
          "err_k10,err_k"
       << horizon << ",dist_err_k" << horizon << "_m\n";
  // Windows kept for the image-plane figure: (twist, noise) → predictions.
  std::vector<WindowPrediction> fig_model0, fig_truth10;
  std::vector<std::vector<double>> full_track_v;  // whole flight in the virtual camera
  std::mt19937_64 rng(opt.seed);
  int window_count = 0;
  for (int f = 0; f < flights; ++f) {
    const auto& tr = truths[static_cast<std::size_t>(f)];
    if (tr.size() < 2) continue;
    const std::int64_t sub_us = tr[1].utime - tr[0].utime;
    const int stride =
        sub_us > 0 ? static_cast<int>(std::llround(dt * 1e6 / static_cast<double>(sub_us))) : 0;
    if (stride < 1) continue;
    if (f == 0) {
      for (const auto& s : tr) {
        if (std::isfinite(s.mission_time_s)) {
          const Vec2 sv = model.compensatedImage(s.q_wb, s.q_cl);
          full_track_v.push_back({s.mission_time_s, sv.x(), sv.y()});
        }
      }
    }
    std::vector<std::size_t> starts;
    for (std::size_t i = 0; i < tr.size(); i += static_cast<std::size_t>(stride)) {
      if (std::isfinite(tr[i].mission_time_s)) starts.push_back(i);
    }
    int wi = 0;
    for (std::size_t i0 : starts) {
      const double sign = (rng() & 1u) ? 1.0 : -1.0;
      bool any = false;
      for (TwistSource tw : twists) {
        for (double nz : noises) {
          PredictionSetup setup;
          setup.horizon = horizon;
          setup.dt_s = dt;
          setup.twist = tw;
          setup.depth_error = sign * nz;
          WindowPrediction w;
          if (!predictWindow(tr, i0, stride, setup, model, &w)) continue;
          any = true;
          double diff = 0;
          for (std::size_t k = 0; k < w.s_bearing.size(); ++k) {
            diff = std::max(diff, (w.s_bearing[k] - w.s_homogeneous[k]).norm());
          }
          for (bool bearing : {true, false}) {
            Series& s = seriesOf(tw, nz, bearing);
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
            wcsv << f << "," << wi << "," << w.mission_time_s << "," << twistName(tw) << ","
                 << 100 * nz << "," << setup.depth_error << ","
                 << (bearing ? "bearing" : "homogeneous") << "," << (w.finite ? 1 : 0) << ","
                 << e_at(5) << "," << e_at(10) << "," << e_at(horizon) << ","
                 << s.dist_err_end.back() << "\n";
          }
          if (f == 0 && tw == TwistSource::kModel && nz == 0.0) fig_model0.push_back(w);
          if (f == 0 && tw == TwistSource::kTruth && nz == 0.10) fig_truth10.push_back(w);
        }
      }
      if (any) {
        ++wi;
        ++window_count;
      }
    }
  }
  wcsv.close();

  // Error-norm vs horizon step.
  {
    std::ofstream c(dir + "/error_vs_step.csv");
    c << "twist,model,depth_noise_percent,step,t_s,windows,mean,p50,p95,max\n";
    for (const auto& s : series) {
      for (int k = 0; k <= horizon; ++k) {
        const auto& e = s.err[static_cast<std::size_t>(k)];
        c << twistName(s.twist) << "," << (s.bearing ? "bearing" : "homogeneous") << ","
          << 100 * s.noise << "," << k << "," << k * dt << "," << e.size() << "," << mean(e) << ","
          << percentile(e, 50) << "," << percentile(e, 95) << ","
          << (e.empty() ? NAN : *std::max_element(e.begin(), e.end())) << "\n";
      }
      std::vector<std::vector<double>> cols;
      for (int k = 0; k <= horizon; ++k) {
        const auto& e = s.err[static_cast<std::size_t>(k)];
        cols.push_back(
            {static_cast<double>(k), k * dt, mean(e), percentile(e, 50), percentile(e, 95)});
      }
      writeColumns(dir + "/err_" + twistName(s.twist) + "_" +
                       (s.bearing ? "bearing" : "homogeneous") + "_n" + num(100 * s.noise) + ".dat",
                   "step t_s mean p50 p95 (image error norm, normalised units)", cols);
    }
  }

  // Rows.
  const double fx = opt.stack.sim.camera.fx_px;
  const int k_mid = std::min(5, horizon), k_half = std::min(10, horizon);
  std::ostringstream rows_json, md_rows;
  md_rows << "| twist | model | depth_noise_percent | trials | successes | err_mean_k" << k_mid
          << " | err_mean_k" << k_half << " | err_mean_k" << horizon << " | err_p95_k" << horizon
          << " | err_max_k" << horizon << " | err_mean_k" << horizon << "_px | dist_err_mean_k"
          << horizon << "_m | max_diff_bearing_homogeneous |\n|"
          << std::string("---|---|---|---|---|---|---|---|---|---|---|---|---|") << "\n";
  bool first = true;
  for (const auto& s : series) {
    const auto& e_end = s.err[static_cast<std::size_t>(horizon)];
    const double m_mid = mean(s.err[static_cast<std::size_t>(k_mid)]);
    const double m_half = mean(s.err[static_cast<std::size_t>(k_half)]);
    const double m_end = mean(e_end), p95 = percentile(e_end, 95);
    const double mx = e_end.empty() ? NAN : *std::max_element(e_end.begin(), e_end.end());
    const double de = mean(s.dist_err_end);
    const char* mname = s.bearing ? "bearing" : "homogeneous";
    rows_json << (first ? "\n  " : ",\n  ") << "{\"twist\": \"" << twistName(s.twist)
              << "\", \"model\": \"" << mname
              << "\", \"depth_noise_percent\": " << num(100 * s.noise)
              << ", \"trials\": " << s.windows << ", \"successes\": " << s.finite
              << ", \"speed_mps\": " << num(speed) << ", \"err_mean_k" << k_mid
              << "\": " << num(m_mid) << ", \"err_mean_k" << k_half << "\": " << num(m_half)
              << ", \"err_mean_k" << horizon << "\": " << num(m_end) << ", \"err_p95_k" << horizon
              << "\": " << num(p95) << ", \"err_max_k" << horizon << "\": " << num(mx)
              << ", \"err_mean_k" << horizon << "_px\": " << num(m_end * fx)
              << ", \"dist_err_mean_k" << horizon << "_m\": " << num(de)
              << ", \"max_diff_bearing_homogeneous\": " << num(s.max_model_diff) << "}";
    first = false;
    md_rows << "| " << twistName(s.twist) << " | " << mname << " | " << num(100 * s.noise) << " | "
            << s.windows << " | " << s.finite << " | " << num(m_mid) << " | " << num(m_half)
            << " | " << num(m_end) << " | " << num(p95) << " | " << num(mx) << " | "
            << num(m_end * fx, 3) << " | " << num(de) << " | " << num(s.max_model_diff, 3)
            << " |\n";
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  int flights_ok = 0;
  for (const auto& o : out) flights_ok += o.summary.success ? 1 : 0;
  {
    std::ofstream j(dir + "/summary.json");
    j << "{\"experiment\": \"visual-prediction\", \"wall_time_s\": " << num(wall)
      << ", \"jobs\": " << jobs << ", \"seed\": " << opt.seed
      << ", \"quick\": " << (opt.quick ? "true" : "false") << ", \"speed_mps\": " << num(speed)
      << ", \"flights\": " << flights << ", \"flights_succeeded\": " << flights_ok
      << ", \"horizon\": " << horizon << ", \"dt_s\": " << dt << ", \"windows\": " << window_count
      << ", \"rows\": [" << rows_json.str() << "\n]}\n";
  }
  {
    std::ofstream m(dir + "/summary.md");
    m << "# Visual prediction: bearing vector vs homogeneous coordinates (Fig. 7)\n\n";
    m << "Flight: quarter circle at " << num(speed) << " m/s, full stack on the lockstep runner ("
      << flights_ok << "/" << flights << " flights succeeded";
    for (const auto& o : out) {
      if (!o.summary.success) m << "; failure: " << o.summary.reason;
    }
    m << "; SIM_TRUTH recorded at " << cfgs.front().stack.sim.sensors.truth_hz << " Hz). "
      << window_count << " prediction windows, one every " << dt
      << " s of mission time, each N = " << horizon << " steps of dt = " << dt
      << " s from the TRUE state at its start. Error: |s_pred − s_true| in normalised "
         "image coordinates of the real camera (× fx = "
      << fx << " px for pixels); distance error at the last node.\n\n";
    m << md_rows.str() << "\n";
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
    m << "Wall time " << num(wall) << " s on " << jobs << " parallel jobs (seed " << opt.seed
      << ").\n";
  }

  // Fig. 7b: error norm vs horizon step.
  auto errFile = [&](TwistSource tw, bool bearing, double nz) {
    return dir + "/err_" + twistName(tw) + "_" + (bearing ? "bearing" : "homogeneous") + "_n" +
           num(100 * nz) + ".dat";
  };
  runGnuplot(
      dir + "/error_vs_step.gp",
      std::string(kHead) + "set output '" + dir +
          "/error_vs_step.png'\n"
          "set title 'Prediction error over the horizon (" +
          num(speed) +
          " m/s quarter circle, exact depth)'\n"
          "set xlabel 'horizon step k (dt = " +
          num(dt) +
          " s)'\nset ylabel 'mean |s_{pred} - s_{true}| [-] (normalised image units)'\n"
          "set logscale y\nset format y '10^{%L}'\nset key left top\n"
          "plot '" +
          errFile(TwistSource::kTruth, true, 0) +
          "' u 1:3 w lp lw 2 pt 7 lc rgb 'red' t 'bearing vector, true twist', '" +
          errFile(TwistSource::kTruth, false, 0) +
          "' u 1:3 w lp lw 2 pt 5 dt 2 lc rgb 'dark-green' t 'homogeneous, true twist', '" +
          errFile(TwistSource::kModel, true, 0) +
          "' u 1:3 w lp lw 2 pt 6 lc rgb 'orange-red' t 'bearing vector, model twist', '" +
          errFile(TwistSource::kModel, false, 0) +
          "' u 1:3 w lp lw 2 pt 4 dt 2 lc rgb 'forest-green' t 'homogeneous, model twist'\n");
  runGnuplot(
      dir + "/error_vs_step_depth_noise.gp",
      std::string(kHead) + "set output '" + dir +
          "/error_vs_step_depth_noise.png'\n"
          "set title 'Prediction error with a depth / distance error at the start (true twist)'\n"
          "set xlabel 'horizon step k (dt = " +
          num(dt) +
          " s)'\nset ylabel 'mean |s_{pred} - s_{true}| [-] (normalised image units)'\n"
          "set logscale y\nset format y '10^{%L}'\nset key left top\n"
          "plot '" +
          errFile(TwistSource::kTruth, true, 0) +
          "' u 1:3 w l lw 2 lc rgb 'red' t 'bearing, exact d', '" +
          errFile(TwistSource::kTruth, false, 0) +
          "' u 1:3 w l lw 2 dt 2 lc rgb 'dark-green' t 'homogeneous, exact Z', '" +
          errFile(TwistSource::kTruth, true, 0.05) +
          "' u 1:3 w lp lw 2 pt 7 lc rgb 'red' t 'bearing, d ±5 %', '" +
          errFile(TwistSource::kTruth, false, 0.05) +
          "' u 1:3 w lp lw 2 pt 5 dt 2 lc rgb 'dark-green' t 'homogeneous, Z ±5 %', '" +
          errFile(TwistSource::kTruth, true, 0.10) +
          "' u 1:3 w lp lw 2 pt 9 lc rgb 'dark-red' t 'bearing, d ±10 %', '" +
          errFile(TwistSource::kTruth, false, 0.10) +
          "' u 1:3 w lp lw 2 pt 11 dt 2 lc rgb 'forest-green' t 'homogeneous, Z ±10 %'\n");

  // Fig. 7a: a few predicted tracks vs the actual one, in the virtual camera.
  auto writeTracks = [&](const std::string& path, const std::vector<WindowPrediction>& ws) {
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
  };
  writeTracks(dir + "/prediction_tracks_model_n0.dat", fig_model0);
  writeTracks(dir + "/prediction_tracks_truth_n10.dat", fig_truth10);
  writeColumns(dir + "/actual_track_virtual.dat", "mission_time_s sv_x sv_y", full_track_v);
  const std::string panel =
      "set xlabel 's_x in the virtual camera [-]'\nset ylabel 's_y in the virtual camera [-] "
      "(down)'\n"
      "set yrange [*:*] reverse\nset key outside bottom center horizontal\n";
  runGnuplot(dir + "/prediction_image.gp",
             "set terminal pngcairo size 1400,640 font 'Sans,11'\nset grid\nset output '" + dir +
                 "/prediction_image.png'\nset multiplot layout 1,2 title 'Predicted vs actual "
                 "feature tracks over 1 s "
                 "horizons (" +
                 num(speed) + " m/s), rotation-compensated image'\n" + panel +
                 "set title '(a) model twist, exact depth'\nplot '" + dir +
                 "/actual_track_virtual.dat' u 2:3 w l lc rgb 'gray70' t 'whole flight', '" + dir +
                 "/prediction_tracks_model_n0.dat' u 4:5 w l lw 3 lc rgb 'black' t 'actual', '' u "
                 "6:7 w l lw 3 lc rgb 'red' t 'bearing vector', '' u 8:9 w l lw 2 dt 2 "
                 "lc rgb 'dark-green' t 'homogeneous (dashed, on top)', '' u 4:5 every "
                 "::0::0 w p pt 7 ps 1.5 lc rgb 'black' t 'start'\n"
                 "set title '(b) true twist, depth/distance ±10 %'\nplot '" +
                 dir + "/actual_track_virtual.dat' u 2:3 w l lc rgb 'gray70' t 'whole flight', '" +
                 dir +
                 "/prediction_tracks_truth_n10.dat' u 4:5 w l lw 3 lc rgb 'black' t 'actual', '' u "
                 "6:7 w l lw 3 lc rgb 'red' t 'bearing vector', '' u 8:9 w l lw 2 dt 2 "
                 "lc rgb 'dark-green' t 'homogeneous (dashed, on top)', '' u 4:5 every "
                 "::0::0 w p pt 7 ps 1.5 lc rgb 'black' t 'start'\nunset multiplot\n");
  return window_count > 0 ? 0 : 1;
}

}  // namespace pcvpc::runner
