#pragma once
/// @file
/// Closed-loop flight of the ControllerNode on its own prediction model (no noise, ideal feature;
/// the body rate follows the commanded one through the model's rate-loop lag,
/// OcpParams::rate_lag_s), shared by the controller tests and `pcvpc_bench solver`. The harness —
/// not the controller — integrates the position from the velocity and computes the true bearing and
/// distance from geometry; the node only ever sees STATE_ESTIMATE messages and answers with
/// CONTROL.

#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

#include "pcvpc/controller/controller_node.hpp"
#include "pcvpc/controller/ocp.hpp"
#include "pcvpc/model/bearing.hpp"
#include "pcvpc/model/pcvpc_model.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/publisher.hpp"

namespace pcvpc::controller::bench {

/// Camera-frame landmark position of a body at p_w with attitude q_wb.
inline Vec3 landmarkInCamera(const Vec3& p_w, const model::Quat& q_wb, const Vec3& landmark_p_w,
                             const model::CameraMount& mount) {
  return mount.q_bc.normalized().conjugate() *
         (q_wb.conjugate() * (landmark_p_w - p_w) - mount.p_cb_b);
}

/// State [v_w, q_wb, q_cl, d] with bearing and distance from geometry.
inline State stateFromGeometry(const Vec3& p_w, const Vec3& v_w, const model::Quat& q_wb,
                               const Vec3& landmark_p_w, const model::CameraMount& mount) {
  const Vec3 p_c = landmarkInCamera(p_w, q_wb, landmark_p_w, mount);
  return model::packState(v_w, q_wb, model::bearingQuatFromVector(p_c), p_c.norm());
}

struct LoopOptions {
  double sim_dt_s = 0.002;             ///< model integration step [s]
  double estimate_period_s = 0.01;     ///< STATE_ESTIMATE period (100 Hz) [s]
  double duration_s = 15.0;            ///< flight time [s]
  std::int64_t start_utime = 1000000;  ///< time of the first step [us]
};

/// One record per estimate.
struct LoopSample {
  double t_s = 0;
  Vec3 p_w = Vec3::Zero();  ///< true position (integrated by the harness) [m]
  Vec3 v_w = Vec3::Zero();
  model::Quat q_wb = model::Quat::Identity();
  Vec2 s_c = Vec2::Zero();  ///< true real-camera image coordinates [-]
  bool in_front = true;     ///< landmark in front of the camera (p_c,z > 0)
  int mode = -1;            ///< CONTROL mode in force
};

/// One record per published MPC_PLAN.
struct SolveSample {
  double t_s = 0;
  double solve_ms = 0;
  int evaluations = 0;
  int status = 0;
  double min_image_margin = 0;
  double prepare_ms = 0;
  bool prepared_ahead = false;
  std::int64_t penalty_plans = 0, shifted_plans = 0;
};

struct LoopResult {
  std::vector<LoopSample> samples;
  std::vector<SolveSample> solves;
  std::int64_t failures = 0;
};

/// Flies the node from a hovering start at p0_w with heading yaw0 [rad]. `landmark_p_w` is the true
/// landmark (the controller never sees it: a trajectory mission's path is relative to it, so fly
/// those with the landmark at the origin).
/// `after_estimate` (optional) runs after each estimate was handled (diagnostics).
inline LoopResult flyOnModel(ControllerNode& node, const Vec3& p0_w, double yaw0_rad,
                             const Vec3& landmark_p_w, const LoopOptions& opt,
                             const std::function<void(double t_s)>& after_estimate = nullptr) {
  const ControllerParams& params = node.params();
  const model::PcvpcModel model(params.camera_mount);
  LoopResult result;
  Vec3 p = p0_w;
  model::Quat q0(Eigen::AngleAxisd(yaw0_rad, Vec3::UnitZ()));
  State x = stateFromGeometry(p, Vec3::Zero(), q0, landmark_p_w, params.camera_mount);
  model::Input u;
  u << model::kGravity, 0, 0, 0;
  const RateLoopLag lag(params.ocp.rate_lag_s, opt.sim_dt_s);
  Vec3 omega = Vec3::Zero();  // the plant's body rate
  int mode = -1;
  const auto us = [](double s) { return static_cast<std::int64_t>(std::llround(s * 1e6)); };
  const std::int64_t dt_us = us(opt.sim_dt_s);
  const std::int64_t est_us = us(opt.estimate_period_s);
  const std::int64_t tick_us = node.tickPeriodUs();
  const std::int64_t steps = us(opt.duration_s) / dt_us;
  std::int64_t now = opt.start_utime;

  transport::CallbackPublisher pub([&](const std::string& ch, const void* data, int size) {
    transport::InputCounters counters;
    if (ch == transport::kControl) {
      if (const auto c = transport::decodeChecked<control_cmd_t>(data, size, now, &counters)) {
        u << c->thrust, c->omega_b[0], c->omega_b[1], c->omega_b[2];
        mode = c->mode;
      }
    } else if (ch == transport::kMpcPlan) {
      if (const auto m = transport::decodeChecked<mpc_plan_t>(data, size, now, &counters)) {
        result.solves.push_back({1e-6 * static_cast<double>(now - opt.start_utime), m->solve_ms,
                                 m->iterations, m->status, m->min_image_margin, m->prepare_ms,
                                 m->prepared_ahead != 0, m->penalty_plans, m->shifted_plans});
        result.failures = m->failures;
      }
    }
  });

  std::vector<std::uint8_t> buf;
  for (std::int64_t i = 0; i <= steps; ++i, now += dt_us) {
    const std::int64_t rel = now - opt.start_utime;
    const model::StateView sv = model::unpackState(x);
    if (rel % est_us == 0) {
      // Ideal estimate: true velocity and attitude, bearing and distance from geometry.
      const Vec3 p_c = landmarkInCamera(p, sv.q_wb, landmark_p_w, params.camera_mount);
      state_estimate_t e{};
      e.utime = now;
      for (int j = 0; j < 3; ++j) e.v_w[j] = sv.v_w[j];
      model::toWxyz(sv.q_wb, e.q_wb);
      for (int j = 0; j < 3; ++j) e.omega_b[j] = lag.active ? omega[j] : u[1 + j];
      model::toWxyz(model::bearingQuatFromVector(p_c), e.q_cl);
      e.distance = p_c.norm();
      e.feature_valid = p_c.z() > 0.0;
      e.feature_age_s = 0.0;
      buf.resize(static_cast<std::size_t>(e.getEncodedSize()));
      e.encode(buf.data(), 0, static_cast<int>(buf.size()));
      node.receive(transport::kStateEstimate, buf.data(), static_cast<int>(buf.size()), now, pub);
      if (after_estimate) after_estimate(1e-6 * static_cast<double>(rel));
      LoopSample s;
      s.t_s = 1e-6 * static_cast<double>(rel);
      s.p_w = p;
      s.v_w = sv.v_w;
      s.q_wb = sv.q_wb;
      s.in_front = p_c.z() > 0.0;
      s.s_c = s.in_front ? model::homogeneous(p_c) : Vec2::Constant(1e3);
      s.mode = mode;
      result.samples.push_back(s);
    }
    if (rel % tick_us == 0) node.tick(now, pub);
    const State xn = model.step(x, lag.apply(u, &omega), opt.sim_dt_s);
    p += 0.5 * opt.sim_dt_s * (x.segment<3>(model::kIdxV) + xn.segment<3>(model::kIdxV));
    x = xn;
  }
  return result;
}

}  // namespace pcvpc::controller::bench
