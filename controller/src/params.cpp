#include "pcvpc/controller/params.hpp"

#include <cmath>

#include "pcvpc/params/params.hpp"

namespace pcvpc::controller {

void CostWeights::load(params::ParamReader& r) {
  r.read("q_s", q_s, 0.0, 1e6);
  r.read("q_s_scaling", q_s_scaling, {"distance", "reference_distance", "none"});
  r.read("q_d_per_m2", q_d_per_m2, 0.0, 1e6);
  r.read("q_p", q_p, 0.0, 1e6);
  r.read("q_v_s2_per_m2", q_v_s2_per_m2, 0.0, 1e6);
  r.read("q_q_per_rad2", q_q_per_rad2, 0.0, 1e6);
  r.read("r_thrust_s4_per_m2", r_thrust_s4_per_m2, 1e-9, 1e6);
  r.read("r_omega_s2_per_rad2", r_omega_s2_per_rad2, 1e-9, 1e6);
  r.read("terminal_scale", terminal_scale, 0.0, 1e4);
}

void OcpParams::load(params::ParamReader& r) {
  r.read("horizon", horizon, 1, 40);
  r.read("dt_s", dt_s, 0.005, 0.5);
  r.read("perception_objective", perception_objective);
  r.section("weights", [this](params::ParamReader& w) { weights.load(w); });
  r.read("thrust_min_m_s2", thrust_min_m_s2, 0.0, 50.0);
  r.read("thrust_max_m_s2", thrust_max_m_s2, 1.0, 100.0);
  if (thrust_max_m_s2 <= thrust_min_m_s2) r.fail("thrust_max_m_s2", "must exceed thrust_min_m_s2");
  r.read("omega_max_rad_s", omega_max_rad_s, 0.1, 50.0);
  r.read("s_max", s_max, -5.0, 5.0);
  r.read("s_min", s_min, -5.0, 5.0);
  if (!(s_min.array() < s_max.array()).all()) r.fail("s_min", "must be below s_max component-wise");
  r.read("n_z_min", n_z_min, 0.0, 0.99);
}

void SolverParams::load(params::ParamReader& r) {
  r.read("algorithm", algorithm, {"slsqp", "ccsaq", "mma", "auglag_slsqp", "auglag_lbfgs"});
  r.read("preconditioner", preconditioner, {"gauss_newton", "none"});
  r.read("maxeval", maxeval, 0, 100000);
  r.read("cold_maxeval", cold_maxeval, 0, 100000);
  r.read("maxtime_s", maxtime_s, 0.0, 10.0);
  r.read("ftol_rel", ftol_rel, 0.0, 1.0);
  r.read("xtol_abs", xtol_abs, 0.0, 1.0);
  r.read("fov_tolerance", fov_tolerance, 0.0, 0.1);
  r.read("levenberg", levenberg, 0.0, 1.0);
  r.read("screen_fov_margin", screen_fov_margin, -1.0, 10.0);
  r.read("screen_bound_fraction", screen_bound_fraction, -1.0, 1.0);
  r.read("screen_max_rounds", screen_max_rounds, 1, 20);
  r.read("move_blocks", move_blocks, 1, 1000);
  r.read("inner_maxeval", inner_maxeval, 1, 100000);
  r.read("ccsa_dual_maxeval", ccsa_dual_maxeval, 1, 100000);
  r.read("ccsa_inner_maxeval", ccsa_inner_maxeval, 0, 100000);
}

void MissionParams::load(params::ParamReader& r) {
  r.read("type", type, {"gate_reach", "trajectory", "reference_image"});
  r.read("landmark_p_w", landmark_p_w, -1e4, 1e4);
  r.read("d_star_m", d_star_m, 0.1, 1000.0);
  r.read("s_star", s_star, -5.0, 5.0);
  r.readDegrees("gate_yaw_deg", gate_yaw_rad, -180.0, 180.0);
  r.read("trajectory", trajectory, {"quarter_circle", "circle_fixed_heading", "waypoints"});
  r.read("speed_mps", speed_mps, 0.01, 30.0);
  r.read("passes", passes, 1, 1000);
  r.read("ramp_fraction", ramp_fraction, 0.01, 0.5);
  r.read("waypoints_w", waypoints_w, -1e4, 1e4);
  if (waypoints_w.size() % 3 != 0)
    r.fail("waypoints_w", "length must be a multiple of 3 (x, y, z)");
  if (type == "trajectory" && trajectory == "waypoints" && waypoints_w.size() < 6) {
    r.fail("waypoints_w", "need at least two waypoints for trajectory: waypoints");
  }
  r.read("ref_bearing_c", ref_bearing_c, -1.0, 1.0);
  if (ref_bearing_c.norm() < 1e-6 || ref_bearing_c.z() <= 0.0) {
    r.fail("ref_bearing_c", "must be a direction in front of the camera (z > 0)");
  }
  ref_bearing_c.normalize();
  r.read("ref_distance_m", ref_distance_m, 0.1, 1000.0);
  r.readQuaternion("ref_q_wb", ref_q_wb);
}

void FailsafeParams::load(params::ParamReader& r) {
  r.read("k_v_per_s", k_v_per_s, 0.0, 20.0);
  r.read("max_accel_m_s2", max_accel_m_s2, 0.0, 20.0);
  r.read("k_att_per_s", k_att_per_s, 0.0, 50.0);
  r.read("max_estimate_age_s", max_estimate_age_s, 0.0, 60.0);
}

void ControllerParams::load(params::ParamReader& r) {
  r.section("ocp", [this](params::ParamReader& s) { ocp.load(s); });
  r.section("solver", [this](params::ParamReader& s) { solver.load(s); });
  r.section("mission", [this](params::ParamReader& s) { mission.load(s); });
  r.section("failsafe", [this](params::ParamReader& s) { failsafe.load(s); });
  r.section("camera_mount", [this](params::ParamReader& s) { camera_mount.load(s); });
  r.read("max_solve_rate_hz", max_solve_rate_hz, 0.1, 1000.0);
  r.read("playback_rate_hz", playback_rate_hz, 1.0, 1000.0);
  r.read("stale_timeout_s", stale_timeout_s, 0.001, 10.0);
  r.read("compensate_playback_delay", compensate_playback_delay);
  r.read("publish_on_solve", publish_on_solve);
  r.read("solve_on_new_image", solve_on_new_image);
  int blocked = 0;
  for (int b : solver.move_blocks) blocked += b;
  if (!solver.move_blocks.empty() && blocked != ocp.horizon) {
    r.fail("solver.move_blocks", "block lengths sum to " + std::to_string(blocked) +
                                     ", must equal ocp.horizon (" + std::to_string(ocp.horizon) +
                                     ")");
  }
  r.read("predict_solve_time", predict_solve_time);
  r.read("max_predicted_solve_s", max_predicted_solve_s, 0.0, 1.0);
}

}  // namespace pcvpc::controller
