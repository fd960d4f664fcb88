# PCVPC controller (controller/include/pcvpc/controller/params.hpp). These are the built-in
# defaults; every key is optional. Units are in the key names; angles in YAML only where the key
# ends in _deg.

max_solve_rate_hz: 50.0       # solves at most this often, on STATE_ESTIMATE [Hz]
playback_rate_hz: 20.0        # CONTROL playback of the queued plan [Hz]
publish_on_solve: true       # publish a fresh plan's first input at once (plan starts at the solve)
solve_on_new_image: true     # solve on an estimate with a newer fused image despite the rate limit
predict_solve_time: true     # real time: start the plan after the solve (previous solve's duration)
max_predicted_solve_s: 0.1    # cap on that prediction [s]
stale_timeout_s: 0.2          # estimate older than this (judged against now) -> failsafe [s]

ocp:
  horizon: 20                 # shooting intervals N
  dt_s: 0.05                  # interval length [s] (N dt = 1 s)
  perception_objective: true  # L_p on/off (off: the paper's "without perception" rows)
  weights:
    q_s: [1.0, 1.0]           # virtual-image error; residual d (s_c* - s*) [m] -> [1/m^2]
    q_s_scaling: distance     # distance | reference_distance | none
    q_d_per_m2: 1.0           # (d - d*)^2
    q_p: [2.0, 2.0]           # perception, real image coordinates [-]
    q_v_s2_per_m2: [0.3, 0.3, 0.3]   # velocity error
    q_q_per_rad2: [0.2, 0.2, 1.0]    # attitude error about x, y, z of q*
    r_thrust_s4_per_m2: 0.01         # (c - c*)^2
    r_omega_s2_per_rad2: [0.05, 0.05, 0.05]  # (omega_b - omega*)^2
    terminal_scale: 5.0       # state weights x this at node N
  thrust_min_m_s2: 2.0
  thrust_max_m_s2: 16.0
  omega_max_rad_s: [3.0, 3.0, 1.5]
  s_max: [0.9, 0.5]          # hard FOV constraint on [n(q_cl)]_z at every node
  s_min: [-0.9, -0.5]
  n_z_min: 0.1

solver:
  algorithm: slsqp            # slsqp | ccsaq | mma | auglag_slsqp | auglag_lbfgs
  preconditioner: gauss_newton  # gauss_newton | none
  maxeval: 16                 # per warm-started run
  cold_maxeval: 200           # per cold-started run (first solve)
  maxtime_s: 0.0              # 0 = off (deterministic lockstep runs)
  ftol_rel: 1.0e-6
  xtol_abs: 1.0e-5
  fov_tolerance: 1.0e-4       # accepted FOV violation (bearing units)
  levenberg: 1.0e-6
  screen_fov_margin: 0.2      # FOV rows within this of activity are handed to NLopt
  screen_bound_fraction: 0.25 # bound rows within this fraction of the range are handed to NLopt
  screen_max_rounds: 3
  move_blocks: [1, 1, 1, 1, 2, 2, 2, 2, 4, 4]  # input-change blocks [intervals], sum = horizon; [] = none
  inner_maxeval: 30           # AUGLAG inner solves
  ccsa_dual_maxeval: 200      # CCSAQ/MMA dual iterations
  ccsa_inner_maxeval: 10      # CCSAQ/MMA inner iterations

mission:
  type: gate_reach            # gate_reach | trajectory | reference_image
  landmark_p_w: [6.0, 0.0, 3.0]
  d_star_m: 2.0               # gate reach
  s_star: [0.0, 0.0]
  gate_yaw_deg: 0.0
  trajectory: quarter_circle  # quarter_circle | circle_fixed_heading | waypoints
  speed_mps: 4.0
  passes: 1
  ramp_fraction: 0.45
  waypoints_w: []             # flat list x0, y0, z0, x1, ... [m]
  ref_bearing_c: [0.0, 0.0, 1.0]   # reference image: tag bearing in the real camera
  ref_distance_m: 2.0
  ref_q_wb: [1.0, 0.0, 0.0, 0.0]   # attitude at which the reference image was taken

failsafe:
  k_v_per_s: 1.0
  max_accel_m_s2: 3.0
  k_att_per_s: 5.0
  max_estimate_age_s: 1.0

camera_mount:
  q_bc: [0.5, -0.5, 0.5, -0.5]
  p_cb_b: [0.10, 0.0, 0.05]
