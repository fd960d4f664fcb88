#include "pcvpc/runner/ibvs_baseline.hpp"
#include "pcvpc/runner/report.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <Eigen/Dense>

#include "pcvpc/controller/controller_node.hpp"
#include "pcvpc/model/bearing.hpp"
#include "pcvpc/model/interaction.hpp"
#include "pcvpc/params/params.hpp"
#include "pcvpc/runner/experiment.hpp"
#include "pcvpc/runner/plots.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"

namespace pcvpc::runner {

using model::Quat;
using model::Vec2;
using model::Vec3;

void IbvsParams::load(params::ParamReader& r) {
  r.read("lambda_per_s", lambda_per_s, 0.0, 20.0);
  r.read("lambda_d_per_s", lambda_d_per_s, 0.0, 20.0);
  r.read("max_feedback_speed_mps", max_feedback_speed_mps, 0.0, 30.0);
  r.read("k_v_per_s", k_v_per_s, 0.0, 50.0);
  r.read("max_accel_m_s2", max_accel_m_s2, 0.0, 50.0);
  r.read("max_vertical_accel_m_s2", max_vertical_accel_m_s2, 0.0, 50.0);
  r.read("k_att_per_s", k_att_per_s, 0.0, 100.0);
  r.read("k_yaw_per_s", k_yaw_per_s, 0.0, 100.0);
  r.read("feedforward", feedforward);
  r.read("rate_hz", rate_hz, 1.0, 1000.0);
}

Vec6 ibvsCameraTwist(const Vec2& s, const Vec2& s_star, double Z, double lambda) {
  const Eigen::Matrix<double, 2, 6> L = model::pointInteractionMatrix(s.x(), s.y(), Z);
  // L⁺ = Lᵀ (L Lᵀ)⁻¹ (L has full row rank 2 for a finite Z).
  const Eigen::Matrix<double, 6, 2> L_pinv = L.transpose() * (L * L.transpose()).inverse();
  return -lambda * L_pinv * (s - s_star);
}

Vec3 ibvsTranslationalVelocity(const Vec2& s, const Vec2& s_star, double Z, const Vec3& n, double d,
                               double d_star, double lambda, double lambda_d) {
  const Eigen::Matrix<double, 2, 3> Lv =
      model::pointInteractionMatrix(s.x(), s.y(), Z).leftCols<3>();
  const Eigen::Matrix<double, 3, 2> Lv_pinv = Lv.transpose() * (Lv * Lv.transpose()).inverse();
  return -lambda * Lv_pinv * (s - s_star) + lambda_d * (d - d_star) * n.normalized();
}

// ------------------------------------------------------------------------------------------------
IbvsLaw::IbvsLaw(const IbvsParams& params, const controller::ControllerParams& controller_params)
    : params_(params), cp_(controller_params), gravity_(model::kGravity) {
  cp_.camera_mount.q_bc.normalize();
}

IbvsLaw::Output IbvsLaw::command(const Vec3& v_w, const Quat& q_wb_in, const Quat& q_cl, double d,
                                 const controller::HorizonReference& ref, int k) const {
  Output o;
  const Quat q_wb = q_wb_in.normalized();
  const Quat& q_bc = cp_.camera_mount.q_bc;
  const Vec3 n_c = model::bearingOf(q_cl.normalized());
  const Vec3 n_w = q_wb * (q_bc * n_c);
  Vec3 n_v = q_bc.conjugate() * n_w;  // virtual camera: R_wv = R(q_bc)
  // The law needs the point in front of the virtual camera; keep it defined (n_z ≥ 0.1) beyond.
  if (n_v.z() < 0.1) n_v = Vec3(n_v.x(), n_v.y(), 0.1).normalized();
  o.s_v = model::homogeneous(n_v);
  o.d = d;
  o.s_star = ref.s_star[static_cast<std::size_t>(k)];
  o.d_star = ref.d_star[static_cast<std::size_t>(k)];
  const double Z = d * n_v.z();
  const Vec3 v_v = ibvsTranslationalVelocity(o.s_v, o.s_star, Z, n_v, d, o.d_star,
                                             params_.lambda_per_s, params_.lambda_d_per_s);
  Vec3 v_fb = q_bc * v_v;
  if (v_fb.norm() > params_.max_feedback_speed_mps)
    v_fb *= params_.max_feedback_speed_mps / v_fb.norm();
  Vec3 v_ff = Vec3::Zero(), a_ff = Vec3::Zero();
  double yaw_rate_ff = 0.0;
  const Vec3 g_w(0.0, 0.0, -gravity_);
  if (params_.feedforward) {
    const auto ks = static_cast<std::size_t>(k);
    v_ff = ref.v_star[ks];
    const Quat& q_star = ref.q_star[ks];
    a_ff = q_star * Vec3(0.0, 0.0, ref.u_star[ks][0]) + g_w;
    yaw_rate_ff = (q_star * ref.u_star[ks].segment<3>(1)).z();
  }
  o.v_cmd_w = v_fb + v_ff;
  Vec3 a_fb = params_.k_v_per_s * (o.v_cmd_w - v_w);
  const double a_h = std::hypot(a_fb.x(), a_fb.y());
  if (a_h > params_.max_accel_m_s2) {
    a_fb.x() *= params_.max_accel_m_s2 / a_h;
    a_fb.y() *= params_.max_accel_m_s2 / a_h;
  }
  a_fb.z() =
      std::clamp(a_fb.z(), -params_.max_vertical_accel_m_s2, params_.max_vertical_accel_m_s2);
  o.a_cmd_w = a_fb + a_ff;
  // Heading: face the landmark (horizontal direction of the estimated bearing).
  o.yaw_cmd_rad =
      std::hypot(n_w.x(), n_w.y()) > 1e-3 ? std::atan2(n_w.y(), n_w.x()) : model::yawOf(q_wb);
  const Quat q_des =
      controller::ReferenceGenerator::attitudeFromAcceleration(o.a_cmd_w, o.yaw_cmd_rad, gravity_);
  const Vec3 f_w = o.a_cmd_w - g_w;
  const Vec3 z_b = q_wb * Vec3::UnitZ();
  const auto& b = cp_.ocp;
  const double c = std::clamp(f_w.dot(z_b), b.thrust_min_m_s2, b.thrust_max_m_s2);
  const Vec3 e = model::quatErrorVector(q_des, q_wb);  // body → desired, in B (small angles)
  Vec3 omega(params_.k_att_per_s * e.x(), params_.k_att_per_s * e.y(), params_.k_yaw_per_s * e.z());
  omega += q_wb.conjugate() * Vec3(0.0, 0.0, yaw_rate_ff);
  for (int i = 0; i < 3; ++i)
    omega[i] = std::clamp(omega[i], -b.omega_max_rad_s[i], b.omega_max_rad_s[i]);
  o.u = model::packInput(c, omega);
  return o;
}

// ------------------------------------------------------------------------------------------------
namespace {

bool normOk(const double* q) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  return n > 0.5 && n < 1.5;
}

}  // namespace

IbvsControllerNode::IbvsControllerNode(const IbvsParams& params,
                                       const controller::ControllerParams& controller_params)
    : params_(params),
      cp_(controller_params),
      law_(params, controller_params),
      refgen_(controller_params.mission, controller_params.camera_mount),
      failsafe_(controller_params.failsafe, controller_params.ocp) {}

std::vector<std::string> IbvsControllerNode::inputChannels() const {
  return {transport::kStateEstimate};
}

std::int64_t IbvsControllerNode::tickPeriodUs() const {
  return static_cast<std::int64_t>(std::llround(1e6 / params_.rate_hz));
}

void IbvsControllerNode::receive(const std::string& channel, const void* data, int size,
                                 std::int64_t now_utime, transport::Publisher& /*out*/) {
  if (channel != transport::kStateEstimate) return;
  const auto est = transport::decodeChecked<state_estimate_t>(data, size, now_utime, &counters_);
  if (!est) return;
  if (!gate_.accept(est->utime)) {
    ++counters_.dropped_order;
    return;
  }
  if (est->flags & state_estimate_t::FLAG_NOT_INITIALISED) return;
  if (!normOk(est->q_wb) ||
      (est->feature_valid && (!normOk(est->q_cl) || !(est->distance > 0.0)))) {
    ++counters_.dropped_invalid;
    return;
  }
  last_ = *est;
  has_estimate_ = true;
  if (est->feature_valid && !mission_started_) {
    mission_started_ = true;
    mission_t0_utime_ = est->utime;
  }
}

control_cmd_t IbvsControllerNode::commandAt(std::int64_t now_utime) {
  control_cmd_t cmd{};
  cmd.utime = now_utime;
  model::Input u = failsafe_.hover();
  std::int8_t mode = control_cmd_t::MODE_IDLE;
  if (has_estimate_) {
    cmd.estimate_utime = last_.utime;
    const double age_s = 1e-6 * static_cast<double>(now_utime - last_.utime);
    const Vec3 v_w = Eigen::Map<const Vec3>(last_.v_w);
    const Quat q_wb = model::fromWxyz(last_.q_wb).normalized();
    mode = control_cmd_t::MODE_FAILSAFE;
    if (age_s > cp_.stale_timeout_s) {
      u = failsafe_.forAge(age_s, v_w, q_wb);
    } else if (!last_.feature_valid) {
      u = failsafe_.command(v_w, q_wb);
    } else {
      const double t_mission =
          std::max(0.0, 1e-6 * static_cast<double>(now_utime - mission_t0_utime_));
      refgen_.generate(t_mission, 1, cp_.ocp.dt_s, &ref_);
      const IbvsLaw::Output o =
          law_.command(v_w, q_wb, model::fromWxyz(last_.q_cl), last_.distance, ref_, 0);
      u = o.u;
      mode = control_cmd_t::MODE_MPC;
      controller::ControllerNode::toReferenceMessage(ref_, now_utime, cp_.ocp.dt_s, t_mission,
                                                     &ref_msg_);
      ref_pending_ = transport::allFinite(ref_msg_);
    }
  }
  failsafe_.fill(u, mode, &cmd);
  return cmd;
}

void IbvsControllerNode::tick(std::int64_t now_utime, transport::Publisher& out) {
  const control_cmd_t cmd = commandAt(now_utime);
  ++commands_;
  out.publish(transport::kControl, cmd);
  if (ref_pending_) {
    out.publish(transport::kReference, ref_msg_);
    ref_pending_ = false;
  }
}

// ------------------------------------------------------------------------------------------------
// The experiment.
namespace {

struct Cell {
  std::string task;  // "gate_reach" | "quarter_circle"
  int start = 0;
  double speed = 0;
  std::string controller;  // "pcvpc" | "ibvs"
  std::size_t first = 0;   // index of its first trial in the config list
};

void writeTrack(const std::string& path, const FlightEvaluator& e) {
  std::vector<std::vector<double>> rows;
  for (const auto& p : e.track()) {
    rows.push_back({p.t_s, p.p_w.x(), p.p_w.y(), p.p_w.z(), p.s_x, p.s_y, p.d,
                    p.yaw_rad * 180.0 / M_PI, p.has_ref ? p.p_ref_w.x() : NAN,
                    p.has_ref ? p.p_ref_w.y() : NAN, p.has_ref ? p.p_ref_w.z() : NAN,
                    p.tracking_error_m, p.v_w.norm()});
  }
  writeColumns(
      path,
      "t_s x_m y_m z_m s_x s_y d_m yaw_deg ref_x_m ref_y_m ref_z_m tracking_error_m speed_mps",
      rows);
}

const char* kHead = "set terminal pngcairo size 1000,760 font 'Sans,11'\nset grid\n";

std::string landmarkLine(const Vec3& l) {
  std::ostringstream o;
  o << "set arrow from " << l.x() << "," << l.y() - 1.0 << " to " << l.x() << "," << l.y() + 1.0
    << " nohead lw 4 lc rgb 'black'\n";
  return o.str();
}

}  // namespace

int ibvsBaselineExperiment(const ExperimentOptions& opt, int jobs) {
  const int trials = opt.trials > 0 ? opt.trials : 1;
  const std::vector<int> starts =
      opt.quick ? std::vector<int>{1, 3} : std::vector<int>{1, 2, 3, 4, 5};
  std::vector<double> speeds = opt.speeds;
  if (speeds.empty())
    speeds = opt.quick ? std::vector<double>{4.0} : std::vector<double>{2, 4, 6, 8, 9};
  const IbvsParams ibvs;
  const ControllerFactory ibvs_factory = [ibvs](const controller::ControllerParams& cp) {
    return std::make_unique<IbvsControllerNode>(ibvs, cp);
  };
  const char* controllers[] = {"pcvpc", "ibvs"};

  std::vector<TrialConfig> cfgs;
  std::vector<Cell> cells;
  std::vector<std::string> labels;
  auto add = [&](const Cell& cell, const Mission& mission) {
    Cell c = cell;
    c.first = cfgs.size();
    cells.push_back(c);
    for (int k = 0; k < trials; ++k) {
      TrialConfig t;
      t.stack = opt.stack;
      t.mission = mission;
      t.seed = opt.seed + static_cast<std::uint64_t>(k);
      if (c.controller == "ibvs") t.controller_factory = ibvs_factory;
      cfgs.push_back(t);
      labels.push_back(
          c.task + "_" +
          (c.task == "gate_reach" ? "start" + std::to_string(c.start) : "v" + num(c.speed)) + "_" +
          c.controller);
    }
  };
  const auto& mount = opt.stack.controller.camera_mount;
  const ImageBounds image = ImageBounds::of(opt.stack.sim.camera, opt.stack.controller.ocp);
  for (int s : starts) {
    for (const char* ctrl : controllers) {
      Mission m = makeMission("gate_reach_" + std::to_string(s), 0, 1, mount);
      if (opt.quick) m.scenario.duration_s = 6.0;
      Cell c;
      c.task = "gate_reach";
      c.start = s;
      c.controller = ctrl;
      add(c, m);
    }
  }
  for (double v : speeds) {
    for (const char* ctrl : controllers) {
      Cell c;
      c.task = "quarter_circle";
      c.speed = v;
      c.controller = ctrl;
      add(c, makeMission("quarter_circle", v, 1, mount));
    }
  }

  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<TrialOutcome> out = runTrials(cfgs, jobs, "ibvs-baseline");
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string dir = opt.out_dir;

  // Every trial.
  {
    std::ofstream f(dir + "/trials.csv");
    f << "trial,label,controller,success,reason,duration_s,time_to_converge_s,average_speed_mps,"
         "final_position_error_m,tracking_rmse_m,tracking_max_m,max_altitude_change_m,min_true_fov_"
         "margin,"
         "tag_lost_total_s,tag_lost_longest_s,frames,detections,failsafe_commands,sim_time_s,wall_"
         "time_s\n";
    for (std::size_t i = 0; i < out.size(); ++i) {
      const auto& s = out[i].summary;
      std::string reason = s.reason;
      std::replace(reason.begin(), reason.end(), ',', ';');
      std::replace(reason.begin(), reason.end(), '"', '\'');
      f << i << "," << labels[i] << "," << (cfgs[i].controller_factory ? "ibvs" : "pcvpc") << ","
        << (s.success ? 1 : 0) << ",\"" << reason << "\"," << s.duration_s << ","
        << s.time_to_converge_s << "," << s.average_speed_mps << "," << s.final_position_error_m
        << "," << s.tracking_rmse_m << "," << s.tracking_max_m << "," << s.max_altitude_change_m
        << "," << s.min_true_fov_margin << "," << s.tag_lost_total_s << "," << s.tag_lost_longest_s
        << "," << s.frames << "," << s.detections << "," << s.failsafe_commands << ","
        << out[i].sim_time_s << "," << out[i].wall_time_s << "\n";
    }
  }

  // Rows.
  std::vector<Fields> gate_rows, qc_rows;
  bool pcvpc_all_ok = true;
  int ok_by_ctrl[2] = {0, 0}, n_by_ctrl[2] = {0, 0};
  for (const Cell& c : cells) {
    int ok = 0;
    std::string first_failure;
    std::vector<double> ttc, spd, fin, rmse, tmax, dz, margin, lost;
    for (int k = 0; k < trials; ++k) {
      const auto& s = out[c.first + static_cast<std::size_t>(k)].summary;
      ok += s.success ? 1 : 0;
      if (!s.success && first_failure.empty()) first_failure = s.reason;
      if (s.time_to_converge_s >= 0) ttc.push_back(s.time_to_converge_s);
      if (s.average_speed_mps > 0) spd.push_back(s.average_speed_mps);
      fin.push_back(s.final_position_error_m);
      rmse.push_back(s.tracking_rmse_m);
      tmax.push_back(s.tracking_max_m);
      dz.push_back(s.max_altitude_change_m);
      margin.push_back(s.min_true_fov_margin);
      lost.push_back(s.tag_lost_longest_s);
    }
    const int ci = c.controller == "ibvs" ? 1 : 0;
    ok_by_ctrl[ci] += ok;
    n_by_ctrl[ci] += trials;
    if (ci == 0 && ok < trials) pcvpc_all_ok = false;
    Fields r;
    r.emplace_back("task", jsonString(c.task));
    if (c.task == "gate_reach") {
      r.emplace_back("start", std::to_string(c.start));
    } else {
      r.emplace_back("speed_mps", num(c.speed));
    }
    r.emplace_back("controller", jsonString(c.controller));
    r.emplace_back("trials", std::to_string(trials));
    r.emplace_back("successes", std::to_string(ok));
    if (c.task == "gate_reach") {
      r.emplace_back("time_to_converge_s", num(meanFinite(ttc)));
      r.emplace_back("average_speed_mps", num(meanFinite(spd)));
      r.emplace_back("final_position_error_m", num(meanFinite(fin)));
    } else {
      r.emplace_back("tracking_rmse_m", num(meanFinite(rmse)));
      r.emplace_back("tracking_max_m", num(meanFinite(tmax)));
      r.emplace_back("max_altitude_change_m", num(meanFinite(dz)));
    }
    r.emplace_back("min_fov_margin", num(meanFinite(margin)));
    r.emplace_back("tag_lost_longest_s", num(meanFinite(lost)));
    r.emplace_back("failure", jsonString(first_failure));
    (c.task == "gate_reach" ? gate_rows : qc_rows).push_back(r);
  }
  {
    std::ofstream j(dir + "/summary.json");
    j << "{\"experiment\": \"ibvs-baseline\", \"wall_time_s\": " << num(wall)
      << ", \"jobs\": " << jobs << ", \"seed\": " << opt.seed
      << ", \"quick\": " << (opt.quick ? "true" : "false") << ", \"ibvs\": {"
      << "\"lambda_per_s\": " << ibvs.lambda_per_s
      << ", \"lambda_d_per_s\": " << ibvs.lambda_d_per_s
      << ", \"max_feedback_speed_mps\": " << ibvs.max_feedback_speed_mps
      << ", \"k_v_per_s\": " << ibvs.k_v_per_s << ", \"rate_hz\": " << ibvs.rate_hz
      << ", \"feedforward\": " << (ibvs.feedforward ? "true" : "false") << "}, \"rows\": [";
    bool first = true;
    for (const auto* rows : {&gate_rows, &qc_rows}) {
      for (const auto& r : *rows) {
        j << (first ? "\n  " : ",\n  ") << "{";
        first = false;
        for (std::size_t k = 0; k < r.size(); ++k)
          j << (k ? ", " : "") << "\"" << r[k].first << "\": " << r[k].second;
        j << "}";
      }
    }
    j << "\n]}\n";
  }
  {
    std::ofstream m(dir + "/summary.md");
    m << "# PCVPC vs a classical IBVS baseline\n\n";
    m << "IBVS: one point feature (tag centre) in the rotation-free virtual camera, v = -λ L_v⁺ (s "
         "- s*) + "
         "λ_d (d - d*) n with Z = d·n_z (λ = "
      << ibvs.lambda_per_s << " 1/s, λ_d = " << ibvs.lambda_d_per_s << " 1/s, feedback speed ≤ "
      << ibvs.max_feedback_speed_mps
      << " m/s), plus the reference velocity/acceleration/heading rate as feedforward "
         "on trajectories; a velocity loop (k_v = "
      << ibvs.k_v_per_s
      << " 1/s) gives thrust direction and collective thrust, body rates from the attitude error, "
         "heading facing the landmark. Same estimator, same estimate-only interface, same thrust "
         "and rate bounds "
         "as PCVPC; no field-of-view constraint and no prediction.\n\n";
    m << "## Gate reaching (Table I starts)\n\n";
    writeMarkdownTable(m, gate_rows);
    m << "\n";
    m << "## Quarter circle\n\n";
    writeMarkdownTable(m, qc_rows);
    m << "\n";
    m << "Totals: PCVPC " << ok_by_ctrl[0] << "/" << n_by_ctrl[0] << ", IBVS " << ok_by_ctrl[1]
      << "/" << n_by_ctrl[1]
      << " flights succeeded (success criteria of DESIGN §7). min_fov_margin: smallest distance of "
         "the true "
         "feature to the image edge in normalised coordinates (negative: it left the image).\n\n";
    m << "Wall time " << num(wall) << " s on " << jobs << " parallel jobs (seed " << opt.seed
      << ").\n";
  }

  // Plots: paths and image tracks, first trial of each cell.
  for (const Cell& c : cells) {
    const std::string tag =
        (c.task == "gate_reach" ? "gate_start" + std::to_string(c.start) : "qc_v" + num(c.speed)) +
        "_" + c.controller;
    writeTrack(dir + "/track_" + tag + ".dat", *out[c.first].evaluator);
  }
  const Vec3 landmark = cfgs.front().mission.scenario.landmark.p_w;
  {
    const Vec3 g = cfgs.front().mission.eval.goal_p_w;
    std::ostringstream p;
    p << kHead << "set output '" << dir << "/gate_paths.png'\n"
      << "set title 'Gate reaching: PCVPC (solid) vs IBVS (dashed), top view'\nset xlabel 'x_W "
         "[m]'\n"
      << "set ylabel 'y_W [m]'\nset size ratio -1\nset key outside right\n"
      << landmarkLine(landmark) << "plot ";
    bool first = true;
    for (const Cell& c : cells) {
      if (c.task != "gate_reach") continue;
      const bool ok = out[c.first].summary.success;
      p << (first ? "" : ", ") << "'" << dir << "/track_gate_start" << c.start << "_"
        << c.controller << ".dat' u 2:3 w l lw 2 " << (c.controller == "ibvs" ? "dt 2 " : "")
        << "lc " << c.start << " t '" << c.controller << " start " << c.start
        << (ok ? "" : " (failed)") << "'";
      first = false;
    }
    p << ", '-' u 1:2 w p pt 7 ps 2 lc rgb 'red' t 'goal'\n" << g.x() << " " << g.y() << "\ne\n";
    runGnuplot(dir + "/gate_paths.gp", p.str());
    std::ostringstream im;
    im << kHead << "set output '" << dir << "/gate_image.png'\n"
       << "set title 'Gate reaching: true feature track in the real image, PCVPC (solid) vs IBVS "
          "(dashed)'\n"
       << imageFrameGnuplot(image) << "set key outside right\nplot ";
    first = true;
    for (const Cell& c : cells) {
      if (c.task != "gate_reach") continue;
      im << (first ? "" : ", ") << "'" << dir << "/track_gate_start" << c.start << "_"
         << c.controller << ".dat' u 5:6 w l lw 2 " << (c.controller == "ibvs" ? "dt 2 " : "")
         << "lc " << c.start << " t '" << c.controller << " start " << c.start << "'";
      first = false;
    }
    im << "\n";
    runGnuplot(dir + "/gate_image.gp", im.str());
  }
  for (double v : speeds) {
    const std::string vt = "qc_v" + num(v);
    std::string ok_p = "?", ok_i = "?";
    for (const Cell& c : cells) {
      if (c.task == "quarter_circle" && c.speed == v) {
        (c.controller == "ibvs" ? ok_i : ok_p) = out[c.first].summary.success ? "ok" : "failed";
      }
    }
    std::ostringstream p;
    p << kHead << "set output '" << dir << "/" << vt << "_paths.png'\n"
      << "set title 'Quarter circle at " << num(v) << " m/s: PCVPC (" << ok_p << ") vs IBVS ("
      << ok_i << "), top view'\nset xlabel 'x_W [m]'\nset ylabel 'y_W [m]'\nset size ratio -1\n"
      << landmarkLine(landmark) << "plot '" << dir << "/track_" << vt
      << "_pcvpc.dat' u 9:10 w l dt 3 lw 1.5 lc rgb 'gray40' t 'reference', '" << dir << "/track_"
      << vt << "_pcvpc.dat' u 2:3 w l lw 2 lc rgb 'blue' t 'PCVPC', '" << dir << "/track_" << vt
      << "_ibvs.dat' u 2:3 w l lw 2 lc rgb 'red' t 'IBVS'\n";
    runGnuplot(dir + "/" + vt + "_paths.gp", p.str());
    std::ostringstream im;
    im << kHead << "set output '" << dir << "/" << vt << "_image.png'\n"
       << "set title 'Quarter circle at " << num(v)
       << " m/s: true feature track in the real image'\n"
       << imageFrameGnuplot(image) << "plot '" << dir << "/track_" << vt
       << "_pcvpc.dat' u 5:6 w l lw 2 lc rgb 'blue' t 'PCVPC', '" << dir << "/track_" << vt
       << "_ibvs.dat' u 5:6 w l lw 2 lc rgb 'red' t 'IBVS'\n";
    runGnuplot(dir + "/" + vt + "_image.gp", im.str());
    std::ostringstream alt;
    alt << kHead << "set output '" << dir << "/" << vt << "_altitude.png'\n"
        << "set title 'Quarter circle at " << num(v)
        << " m/s: altitude'\nset xlabel 'time [s]'\nset ylabel 'z_W [m]'\n"
        << "plot '" << dir << "/track_" << vt
        << "_pcvpc.dat' u 1:4 w l lw 2 lc rgb 'blue' t 'PCVPC', '" << dir << "/track_" << vt
        << "_ibvs.dat' u 1:4 w l lw 2 lc rgb 'red' t 'IBVS'\n";
    runGnuplot(dir + "/" + vt + "_altitude.gp", alt.str());
  }
  return pcvpc_all_ok ? 0 : 1;
}

}  // namespace pcvpc::runner
