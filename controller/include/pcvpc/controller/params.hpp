#pragma once
/// @file
/// Parameters of the PCVPC controller: the optimal control problem (paper eq. (7)–(12), DESIGN §5),
/// the NLopt solver, the mission (reference generation), the failsafe law and the real-time loop.
/// Every field has an in-class default, a YAML key equal to its name and a range checked by load().
/// config/controller.yaml holds the same defaults.

#include <string>
#include <vector>

#include "pcvpc/model/camera.hpp"
#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::params {
class ParamReader;
}

namespace pcvpc::controller {

using model::Vec2;
using model::Vec3;
using model::Vec4;

/// Stage-cost weights. Every cost term is a weighted sum of squared residuals, Σ w r².
struct CostWeights {
  /// Visual-servoing weight on the rotation-compensated image error s_c* − s*, eq. (8)–(9), (x, y).
  /// With `q_s_scaling: distance` the residual is d·(s_c* − s*) [m] (image error × distance ≈
  /// lateral metres, the paper's "dynamic Q_vs"), so the unit is [1/m²].
  Vec2 q_s{1.0, 1.0};
  /// How the image error is scaled: "distance" (× predicted d, default), "reference_distance"
  /// (× d*), "none".
  std::string q_s_scaling = "distance";
  double q_d_per_m2 = 1.0;  ///< distance error (d − d*)² weight [1/m²], eq. (8)
  /// Perception weight on the real camera's image coordinates s_c = [n(q_cl)]_z, eq. (10) [-].
  Vec2 q_p{2.0, 2.0};
  Vec3 q_v_s2_per_m2{0.3, 0.3, 0.3};  ///< velocity error v_w − v* weight, eq. (11) [s²/m²]
  /// Attitude error quatErrorVector(q_wb, q*) weight (about the x, y, z axes of q*), eq. (11)
  /// [1/rad²].
  Vec3 q_q_per_rad2{0.2, 0.2, 1.0};
  double r_thrust_s4_per_m2 = 0.01;            ///< input regulariser (c − c*)² [s⁴/m²]
  Vec3 r_omega_s2_per_rad2{0.05, 0.05, 0.05};  ///< input regulariser (ω_b − ω*)² [s²/rad²]
  double terminal_scale = 5.0;  ///< factor on all state weights at the last node N [-]

  void load(params::ParamReader& r);
};

/// The optimal control problem (single shooting over N inputs).
struct OcpParams {
  int horizon = 20;    ///< number of shooting intervals N [-]
  double dt_s = 0.05;  ///< interval length [s] (DESIGN §5: the paper's 0.5 s is a typo)
  /// Perception objective L_p on/off (off reproduces the paper's "without perception" rows).
  bool perception_objective = true;
  CostWeights weights;
  double thrust_min_m_s2 = 2.0;   ///< collective thrust lower bound c_min [m/s²], eq. (12)
  double thrust_max_m_s2 = 16.0;  ///< collective thrust upper bound c_max [m/s²], eq. (12)
  /// |ω_b| bounds per axis [rad/s], eq. (12). Well inside what the vehicle can do: the model has
  /// no rate-loop lag (t63 ≈ 58 ms in the simulator), and at 6 rad/s the plan's pitch/roll steps
  /// overshoot so far that the vehicle flips (measured in the full-stack lockstep runs).
  Vec3 omega_max_rad_s{3.0, 3.0, 1.5};
  /// Hard FOV constraint s_min ≤ [n]_z ≤ s_max on the real camera (eq. (7)), written smoothly as
  /// n_x − s_max,x n_z ≤ 0, s_min,x n_z − n_x ≤ 0 (same for y), plus n_z ≥ n_z_min.
  /// [-] normalised image coordinates (image edge: 1.19, 0.89). s_y is kept to 0.5 (DESIGN says
  /// 0.65): the unmodelled rate lag makes the real pitch overshoot the plan by 0.14–0.16 in s_y when
  /// a gate reach starts (full-stack lockstep, gate reach 3), which at 0.65 pushed the tag's upper
  /// corners out of the image.
  Vec2 s_max{0.9, 0.5};
  Vec2 s_min{-0.9, -0.5};  ///< [-]
  double n_z_min = 0.1;    ///< minimum optical-axis component of the bearing [-]

  void load(params::ParamReader& r);
};

/// The NLopt solver (DESIGN §5: single shooting, exact gradients, one mconstraint).
struct SolverParams {
  /// "slsqp" (default), "ccsaq", "mma", "auglag_slsqp", "auglag_lbfgs".
  std::string algorithm = "slsqp";
  /// "gauss_newton": optimise over z with U = U_warm + L⁻ᵀ z, L Lᵀ the Gauss–Newton Hessian at the
  /// warm start, so the solver's initial identity Hessian is the Gauss–Newton one (input bounds
  /// become linear inequality rows); "none": optimise the inputs directly with box bounds.
  std::string preconditioner = "gauss_newton";
  int maxeval = 16;  ///< objective evaluations per warm-started solver run [-] (0 = no cap)
  /// Evaluations of a cold-started run (the first solve, from hover): SQP iterates approach the
  /// optimum from outside the FOV set and only feasible iterates are kept, so a cold start needs
  /// more than a warm one [-] (0 = no cap).
  int cold_maxeval = 200;
  double maxtime_s = 0.0;       ///< wall-time cap per solve [s] (0 = off, for deterministic runs)
  double ftol_rel = 1e-6;       ///< relative objective tolerance [-]
  double xtol_abs = 1e-5;       ///< absolute step tolerance on the decision variables [-]
  double fov_tolerance = 1e-4;  ///< accepted FOV constraint violation (bearing units) [-]
  double levenberg = 1e-6;      ///< relative Levenberg term added to the Gauss–Newton Hessian [-]
  /// Constraint screening (the solver's dense QP costs grow with its row count): a FOV row of node
  /// k is handed to NLopt when its value at the warm start's rollout is above −screen_fov_margin
  /// (bearing units); every row at every node is verified after the solve and violated rows are
  /// added for another run (at most screen_max_rounds runs, the last with every row). Only for
  /// warm starts (shifted previous solutions); a negative margin hands all rows.
  double screen_fov_margin = 0.2;
  /// Same for the input-bound rows (Gauss–Newton preconditioner only): a bound row is handed when
  /// the warm start is within this fraction of the input range from the bound [-].
  double screen_bound_fraction = 0.25;
  int screen_max_rounds = 3;  ///< solver runs per solve including re-runs with added rows [-]
  /// Move blocking of the correction to the warm start: block b holds the same input change over
  /// move_blocks[b] consecutive intervals (lengths sum to ocp.horizon); the warm start keeps its
  /// per-interval detail. Empty: one block per interval (no blocking). Fewer decision variables
  /// make SLSQP's dense QP — O(rows · n²) per iteration — cheaper: the default's 40 variables
  /// instead of 80 solve 3–5× faster with the same lockstep results (docs/results.md). [intervals]
  std::vector<int> move_blocks{1, 1, 1, 1, 2, 2, 2, 2, 4, 4};
  int inner_maxeval = 30;  ///< AUGLAG: evaluations of each inner solve [-]
  /// CCSAQ/MMA: cap on the iterations of the internal dual problem (NLopt's default, 100000, makes
  /// a single outer iteration take seconds with 100+ constraints) [-].
  int ccsa_dual_maxeval = 200;
  /// CCSAQ/MMA: inner (conservativeness) iterations per outer iteration (0 = NLopt default) [-].
  int ccsa_inner_maxeval = 10;

  void load(params::ParamReader& r);
};

/// What the controller is asked to do; the landmark pose is part of the mission, the vehicle's
/// position never is.
struct MissionParams {
  /// "gate_reach" (s*, d* fixed), "trajectory" (virtual-camera references along a trajectory),
  /// "reference_image" (s*, d* from a detection, as in IBVS).
  std::string type = "gate_reach";
  Vec3 landmark_p_w{6.0, 0.0, 3.0};  ///< landmark (tag centre) position in W [m]
  // gate_reach
  double d_star_m = 2.0;      ///< reference distance [m]
  Vec2 s_star{0.0, 0.0};      ///< reference virtual-camera image coordinates [-]
  double gate_yaw_rad = 0.0;  ///< reference heading (YAML gate_yaw_deg) [rad]; 0 faces +x_W
  // trajectory
  /// "quarter_circle" (DESIGN §7, centre = landmark, r = 8 m, ±45°), "circle_fixed_heading"
  /// (centre (0, 0, 3), r = 4 m, heading 0), "waypoints" (polyline, heading towards the landmark).
  std::string trajectory = "quarter_circle";
  double speed_mps = 4.0;  ///< peak reference speed [m/s]
  int passes = 1;          ///< quarter circle: number of passes (alternating direction) [-]
  double ramp_fraction =
      0.45;  ///< fraction of the path used for each of speed-up and slow-down [-]
  std::vector<double> waypoints_w;  ///< waypoints as a flat list x0, y0, z0, x1, ... [m]
  // reference_image
  Vec3 ref_bearing_c{0.0, 0.0, 1.0};  ///< bearing of the tag in the real camera (normalised) [-]
  double ref_distance_m = 2.0;        ///< distance at the reference image [m]
  model::Quat ref_q_wb{1.0, 0.0, 0.0, 0.0};  ///< attitude at which the reference image was taken

  void load(params::ParamReader& r);
};

/// Failsafe: level attitude, hold zero velocity (no position), a P law on the estimate.
struct FailsafeParams {
  double k_v_per_s = 1.0;       ///< desired acceleration = −k_v v_w [1/s]
  double max_accel_m_s2 = 3.0;  ///< horizontal acceleration limit [m/s²]
  double k_att_per_s = 5.0;     ///< body rate = −k_att · attitude error [1/s]
  /// Beyond this age the estimate is not used at all: level hover thrust, zero rates [s].
  double max_estimate_age_s = 1.0;

  void load(params::ParamReader& r);
};

struct ControllerParams {
  OcpParams ocp;
  SolverParams solver;
  MissionParams mission;
  FailsafeParams failsafe;
  model::CameraMount camera_mount;  ///< must equal the estimator's / the vehicle's mount
  double max_solve_rate_hz = 50.0;  ///< solves at most this often (on STATE_ESTIMATE) [Hz]
  double playback_rate_hz = 20.0;   ///< CONTROL playback rate [Hz]
  double stale_timeout_s = 0.2;     ///< estimate older than this (vs now) → failsafe [s]
  /// Start each plan at the next playback tick, propagating the estimate there with the command
  /// held meanwhile (compensates estimate latency and the playback phase; without it a plan
  /// solved between ticks is played up to one tick late and can leave the FOV between nodes).
  bool compensate_playback_delay = true;
  /// Publish a fresh plan's first input as soon as it is solved (the plan then starts at the solve
  /// time; the 20 Hz playback continues from it). Lowers image → command latency.
  bool publish_on_solve = true;
  /// Solve on an estimate that carries a newer fused image even within the max_solve_rate_hz
  /// period.
  bool solve_on_new_image = true;
  /// With publish_on_solve: start the plan where the solve will end, not where it begins — the
  /// estimate is propagated (command held) over the previous solve's measured duration, capped at
  /// max_predicted_solve_s. Without it a slow solve's plan is played from its second or third
  /// interval, the vehicle meanwhile flies the old command, and the next warm start is off (seen
  /// as 30–66 ms solves at the start of a gate reach). Real-time runs only: the lockstep runner
  /// and log replay model compute time as input delay and turn it off (wall-clock dependent).
  bool predict_solve_time = true;
  double max_predicted_solve_s = 0.1;  ///< cap on that prediction [s]

  void load(params::ParamReader& r);
};

}  // namespace pcvpc::controller
