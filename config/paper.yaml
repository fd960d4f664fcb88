# The paper's configuration as this stack flies Table I, the quarter circle and Table II
# (docs/results/): every key of the four components frozen at the values those rows were
# produced with, so that the paper's experiments stay reproducible when the defaults in config/
# move on (FOV bounds, rate-loop model, fallbacks, the formulation each mission chooses). The
# paper's experiments fly the trapezoid speed profile of their scenario files
# (config/scenarios/quarter_circle.yaml).
#   build/bin/pcvpc_experiment success-rate --config config/paper.yaml --out DIR
# reproduces docs/results/success-rate/summary.json row for row.

sim:
  physics_hz: 1000  # integer in [500, 100000]

  # Rigid body, drag and ground contact.
  vehicle:
    mass_kg: 1.5  # vehicle mass [kg]; in [0.01, 100]
    # principal inertia diag(Jxx, Jyy, Jzz) [kg m^2]
    inertia_kg_m2: [0.035, 0.046, 0.098]  # each in [1e-06, 100]
    arm_length_m: 0.25  # centre to rotor, X frame at ±45° [m]; in [0.01, 5]
    gravity_mps2: 9.81  # |g|, g_w = (0, 0, -g) [m/s^2]; in [0, 100]
    body_drag_n_s_m: [0.05, 0.05, 0.1]  # linear body drag F_b = -D v_air_b [N s/m]; each in [0, 100]
    # rotor (induced) drag at hover, in the rotor plane: F_b = -k · mean(sqrt(T_i/T_hover)) · (v_x,
    # v_y, 0) [N s/m]
    rotor_drag_n_s_m: 0.1  # in [0, 100]
    ground_clearance_m: 0.1  # body-origin height when resting on the ground [m]; in [0, 5]
    # faster downward speed at touchdown = crash (run fails) [m/s]
    max_touchdown_speed_mps: 1.0  # in [0, 100]
    max_touchdown_tilt_deg: 30.0  # larger tilt at touchdown = crash [deg]; in [0, 180]

  # Rotors: first-order thrust lag, separate spin-up/spin-down.
  motors:
    # per rotor (thrust/weight 1.63 with 1.5 kg, c_max 16 m/s^2) [N]
    max_thrust_n: 6.0  # in [0.01, 1000]
    min_thrust_n: 0.0  # per rotor, idle [N]; in [0, 1000]
    tau_up_s: 0.0125  # time constant when the command is above the thrust [s]; in [0.0001, 1]
    tau_down_s: 0.025  # time constant when the command is below the thrust [s]; in [0.0001, 1]
    torque_coeff_m: 0.06  # rotor reaction (yaw) torque per unit thrust [N m / N]; in [1e-05, 1]

  # PX4-like body-rate PID: alpha = P e + I ∫e - D dω/dt (on the measurement); tau = J alpha +
  # ω×Jω.
  rate_control:
    p_1_s: [20.0, 20.0, 8.0]  # P gain = α per rate error [1/s]; each in [0, 1000]
    i_1_s2: [10.0, 10.0, 4.0]  # I gain [1/s^2]; each in [0, 10000]
    d: [0.05, 0.05, 0.0]  # D gain on the measured angular acceleration [-]; each in [0, 10]
    d_cutoff_hz: 30.0  # low-pass on the differentiated rate [Hz]; in [0.1, 1000]
    i_limit_rad_s2: [20.0, 20.0, 10.0]  # anti-windup clamp of the I term [rad/s^2]; each in [0, 1000]
    gyroscopic_feedforward: true  # add ω × J ω to the torque

  # CONTROL handling and the autopilot's failsafe (level, hover, then land) on MODE_FAILSAFE and on a
  # command timeout.
  command:
    timeout_s: 0.2  # no valid CONTROL for longer -> failsafe (hover, then land) [s]; in [0.001, 10]
    # MPC/PLAN_HOLD commands outside [min, max] are rejected (counted) [m/s^2]
    thrust_min_mps2: 0.0  # in [0, 100]
    thrust_max_mps2: 30.0  # upper limit; the mixer saturates at 4·6/1.5 = 16 [m/s^2]; in [0, 100]
    rate_max_rad_s: 15.0  # |ω_i| above this is rejected [rad/s]; in [0, 100]
    # failsafe (MODE_FAILSAFE or a timeout): hold zero vertical speed this long, then descend [s]
    failsafe_hover_s: 2.0  # in [0, 3600]
    failsafe_descent_mps: 0.5  # descent speed when landing [m/s]; in [0.01, 10]
    attitude_gain_1_s: 6.0  # failsafe/hover levelling: ω_sp = k · attitude error [1/s]; in [0, 100]
    # failsafe/hover: c = (g + k (v_z* − v_z)) / cos(tilt) [1/s]
    vertical_speed_gain_1_s: 3.0  # in [0, 100]

  # Sensor streams; latencies delay the delivery, utime stays the measurement time.
  sensors:
    noise_enabled: true  # false: exact IMU/VELOCITY/HEADING (no noise, no biases)
    imu_hz: 200.0  # IMU rate [Hz]; in [1, 2000]
    imu_latency_s: 0.0  # IMU delivery delay [s]; in [0, 1]
    # gyro white noise (ADIS16448) [rad/s/√Hz]
    gyro_noise_density_rad_s_sqrt_hz: 0.000339  # in [0, 1]
    gyro_random_walk_rad_s2_sqrt_hz: 3.9e-05  # gyro bias random walk [rad/s^2/√Hz]; in [0, 1]
    gyro_turn_on_bias_sigma_rad_s: 0.005  # initial gyro bias, 1-sigma per axis [rad/s]; in [0, 1]
    accel_noise_density_m_s2_sqrt_hz: 0.004  # accelerometer white noise [m/s^2/√Hz]; in [0, 10]
    accel_random_walk_m_s3_sqrt_hz: 0.006  # accelerometer bias random walk [m/s^3/√Hz]; in [0, 10]
    # initial accelerometer bias, 1-sigma per axis [m/s^2]
    accel_turn_on_bias_sigma_m_s2: 0.05  # in [0, 10]
    velocity_hz: 50.0  # VELOCITY rate [Hz]; in [1, 1000]
    velocity_latency_s: 0.0  # VELOCITY delivery delay [s]; in [0, 1]
    velocity_sigma_mps: 0.05  # white noise per body axis [m/s]; in [0, 10]
    heading_hz: 50.0  # HEADING rate [Hz]; in [1, 1000]
    heading_latency_s: 0.0  # HEADING delivery delay [s]; in [0, 1]
    heading_sigma_deg: 1.0  # white noise [deg]; in [0, 180]
    heading_bias_deg: 0.0  # constant offset of every HEADING from the true yaw [deg]; in [-180, 180]
    camera_hz: 30.0  # CAMERA frame rate [Hz]; in [1, 500]
    camera_latency_s: 0.0  # delivery delay after the exposure time [s]; in [0, 1]
    truth_hz: 100.0  # SIM_TRUTH rate [Hz]; in [100, 2000]
    status_hz: 10.0  # SIM_STATUS rate [Hz]; in [0.1, 1000]

  # Camera intrinsics (DESIGN §2 default camera).
  camera:
    width_px: 640  # image width [px]; integer in [1, 100000]
    height_px: 480  # image height [px]; integer in [1, 100000]
    fx_px: 268.5  # focal length x [px]; in [0.001, 1e+06]
    fy_px: 268.5  # focal length y [px]; in [0.001, 1e+06]
    cx_px: 319.5  # principal point x [px]; in [-1e+06, 1e+06]
    cy_px: 239.5  # principal point y [px]; in [-1e+06, 1e+06]
    distortion: [0.0, 0.0, 0.0, 0.0, 0.0]  # plumb-bob k1, k2, p1, p2, k3 [-]; each in [-100, 100]

  # Camera pose on the body.
  camera_mount:
    q_bc: [0.5, -0.5, 0.5, -0.5]  # camera -> body rotation; [w, x, y, z], unit norm
    p_cb_b: [0.1, 0.0, 0.05]  # camera centre in B, p_b^{cb} [m]; each in [-10, 10]

  # Scene appearance and image formation.
  render:
    # AprilTag family of the rendered tag
    tag_family: tag36h11  # one of tag36h11 | tag25h9 | tag16h5 | tagStandard41h12
    tag_id: 0  # tag id in the family [-]; integer in [0, 1000000]
    tag_size_m: 1.0  # black-border edge of the tag (AprilTag's tagsize) [m]; in [0.01, 100]
    gate_outer_m: 2.0  # outer edge of the square gate frame; 0 = no gate [m]; in [0, 100]
    gate_bar_m: 0.2  # width of the gate bars [m]; in [0, 50]
    sky_level_dn: 200.0  # sky radiance [DN]; in [0, 255]
    ground_level_dn: 90.0  # ground radiance [DN]; in [0, 255]
    gate_level_dn: 60.0  # gate bars [DN]; in [0, 255]
    tag_black_level_dn: 20.0  # black tag cells [DN]; in [0, 255]
    tag_white_level_dn: 240.0  # white tag cells [DN]; in [0, 255]
    tag_back_level_dn: 150.0  # back side of the tag board [DN]; in [0, 255]
    exposure_gain: 1.0  # multiplies every level [-]; in [0, 100]
    exposure_offset_dn: 0.0  # added after the gain [DN]; in [-255, 255]
    noise_sigma_dn: 0.0  # additive Gaussian pixel noise, 1-sigma; 0 = off [DN]; in [0, 100]
    blur_sigma_px: 0.0  # Gaussian optical blur, 1-sigma; 0 = off [px]; in [0, 20]
    near_plane_m: 0.05  # nothing closer than this camera depth is drawn [m]; in [0.0001, 10]

perception:
  family: tag36h11  # AprilTag family; one of tag36h11 | tag36h10 | tag25h9 | tag16h5
  # tag ids perception measures (TAG tags[]); others are rejected as wrong_id [-]
  accepted_ids: [0]  # integers in [0, 1000000], 1..1000 elements
  tag_size_m: 1.0  # black-border edge length of the tag (AprilTag "tagsize") [m]; in [0.001, 100]
  # black-border edge of each accepted id, in the order of accepted_ids; empty: tag_size_m for every
  # id [m]
  tag_sizes_m: []  # each in [0.001, 100], 0..1000 elements
  # the tag whose bearing, distance and pose fill TAG's top-level fields (the estimator's feature);
  # every other accepted tag is listed in TAG's tags[] only; -1: the first of accepted_ids [-]
  target_id: -1  # integer in [-1, 1000000]
  # quad detection on an image decimated by this factor; 2: 100 % detection down to 24 px tags at ~1
  # ms, 3 loses small tags [-]
  quad_decimate: 2.0  # in [1, 8]
  quad_sigma: 0.0  # Gaussian blur of the segmentation image, 0 = off [px]; in [0, 10]
  nthreads: 1  # detector worker threads [-]; integer in [1, 64]
  refine_edges: true  # snap quad edges to full-resolution gradients
  decode_sharpening: 0.25  # sharpening of the sampled payload [-]; in [0, 10]
  quad_min_cluster_pixels: 5  # smallest connected component considered [px]; integer in [0, 100000]
  # tiles with less local contrast are ignored: skips noise texture (8 DN noise: p50 15 ms at 5, 6 ms
  # at 40, 1.3 ms at 50); tags need more black/white contrast than this (sim: 220 DN) [grey levels]
  quad_min_white_black_diff: 50  # integer in [0, 255]
  quad_max_line_fit_mse: 10.0  # quad edge line-fit MSE limit [px²]; in [0, 1000]
  min_decision_margin: 20.0  # reject decodes with a lower AprilTag decision margin [-]; in [0, 1000]
  # corrected bits allowed (also the detector's bits_corrected; 3 would build a quick-decode table of
  # hundreds of MB) [-]
  max_hamming: 1  # integer in [0, 2]
  max_reprojection_error_px: 2.0  # RMS corner reprojection error limit [px]; in [0.001, 1000]
  # re-measure the border edges and fit them as straight lines in undistorted coordinates
  # (corner_refinement.hpp); distorted: only for frames with non-zero distortion
  refine_corners: always  # one of off | distorted | always
  # frames with distortion: when the frame itself yields no accepted tag, detect again on the frame
  # undistorted to a pinhole camera with the same K (strongly bent borders defeat AprilTag's
  # straight-line quads), then map the corners back and refine them in the frame
  rectify_fallback: true
  # ippe: OpenCV solvePnP(SOLVEPNP_IPPE_SQUARE) on undistorted normalised corners; apriltag:
  # AprilTag's estimate_tag_pose (homography + orthogonal iteration) on the same
  pose_method: ippe  # one of ippe | apriltag
  # ippe only: refine the IPPE pose by Levenberg–Marquardt on the reprojection error
  pose_refine_lm: true
  # the paper's single tag: no landmark bundle
  bundle_ids: []
  bundle_poses_l: []

estimator:
  publish_rate_hz: 100.0  # STATE_ESTIMATE rate of the node [Hz]; in [1, 1000]
  # also publish an estimate right after each fused TAG detection (event-driven, low latency)
  publish_on_tag: true
  # gyro white noise (ADIS16448-like, DESIGN §6) [rad/s/√Hz]
  gyro_noise_rad_s_sqrt_hz: 0.000339  # in [1e-07, 1]
  gyro_bias_rw_rad_s2_sqrt_hz: 3.9e-05  # gyro bias random walk [rad/s²/√Hz]; in [0, 1]
  accel_noise_m_s2_sqrt_hz: 0.004  # accelerometer white noise [m/s²/√Hz]; in [1e-06, 10]
  accel_bias_rw_m_s3_sqrt_hz: 0.006  # accelerometer bias random walk [m/s³/√Hz]; in [0, 10]
  gyro_max_rad_s: 35.0  # |gyro| above this is rejected as invalid [rad/s]; in [1, 1000]
  accel_max_m_s2: 160.0  # |accel| above this is rejected as invalid [m/s²]; in [10, 10000]
  velocity_sigma_m_s: 0.05  # used when a VELOCITY message has sigma == 0 [m/s]; in [0.0001, 10]
  heading_sigma_rad: 0.01745  # used when a HEADING message has sigma == 0 [rad]; in [1e-05, 3]
  tag_bearing_sigma_rad: 0.0026  # bearing noise of a TAG detection, per axis [rad]; in [1e-06, 1]
  tag_distance_sigma_rel: 0.015  # distance noise of a TAG detection, relative [-]; in [1e-05, 1]
  tag_distance_sigma_min_m: 0.005  # floor of the distance noise [m]; in [1e-06, 10]
  # feature process noise (unmodelled landmark / model error): bearing random walk [rad/√s]
  feature_bearing_rw_rad_sqrt_s: 0.002  # in [0, 1]
  # feature process noise: distance random walk, relative to the distance [1/√s]
  feature_distance_rw_rel_sqrt_s: 0.005  # in [0, 1]
  # true: TAG detections correct the navigation states through the joint covariance (robocentric
  # single-landmark VIO); false: they only correct the feature (Schmidt update, the cross-covariance
  # is still kept consistent)
  tag_corrects_navigation: true
  # angular noise of a detected tag corner per image axis (pixel noise / focal length): sets the 1σ of
  # the PnP rotation (ErrorStateFilter::orientationNoise) [rad]
  tag_corner_sigma_rad: 0.0002  # in [1e-07, 0.1]
  tag_size_m: 1.0  # black-border edge of the tag, for the orientation noise [m]; in [0.001, 100]
  # orientation process noise beyond the gyro's white noise (the gyro-bias error it is not correlated
  # with) [rad/√s]
  feature_orientation_rw_rad_sqrt_s: 0.005  # in [0, 1]
  # Mahalanobis² threshold of a detection's orientation, 3 DoF (99.9 %) [-]
  gate_chi2_tag_orientation: 16.27  # in [0.1, 1e+09]
  # IMU samples averaged for roll/pitch when starting at rest [-]
  init_accel_samples: 20  # integer in [1, 10000]
  init_rest_gyro_rad_s: 0.05  # at rest: every |gyro| of those samples below this [rad/s]; in [0, 10]
  # at rest: |body velocity| below this; otherwise the in-flight alignment [m/s]
  init_rest_speed_m_s: 0.2  # in [0, 10]
  # in-flight alignment: gravity from the IMU and every VELOCITY sample of this window (a respawned
  # estimator) [s]
  init_window_s: 0.5  # in [0.05, 10]
  init_sigma_v_m_s: 0.1  # initial 1σ velocity [m/s]; in [0.0001, 100]
  init_sigma_roll_pitch_rad: 0.1  # initial 1σ roll/pitch [rad]; in [1e-05, 3.2]
  init_sigma_yaw_rad: 0.05  # initial 1σ yaw [rad]; in [1e-05, 3.2]
  init_sigma_gyro_bias_rad_s: 0.01  # initial 1σ gyro bias [rad/s]; in [1e-07, 1]
  init_sigma_accel_bias_m_s2: 0.05  # initial 1σ accelerometer bias [m/s²]; in [1e-06, 10]
  gate_chi2_velocity: 16.27  # Mahalanobis² threshold, 3 DoF (99.9 %) [-]; in [0.1, 1e+09]
  gate_chi2_heading: 10.83  # Mahalanobis² threshold, 1 DoF (99.9 %) [-]; in [0.1, 1e+09]
  gate_chi2_tag: 16.27  # Mahalanobis² threshold, 3 DoF (99.9 %) [-]; in [0.1, 1e+09]
  # after this many consecutive gated VELOCITY (or HEADING) messages the next one is fused ungated: a
  # filter that has drifted away must be able to come back [-]
  gate_max_consecutive_rejections: 10  # integer in [1, 1000000]
  # after this many consecutive gated TAG detections the feature is re-initialised from the next [-]
  tag_max_consecutive_outliers: 5  # integer in [1, 1000000]
  # feature declared lost this long after the last fused image [s]
  feature_lost_age_s: 1.0  # in [0.01, 100]
  # feature dropped when its bearing 1σ exceeds this [rad]
  feature_max_sigma_rad: 0.5  # in [0.001, 3.2]
  min_distance_m: 0.1  # feature dropped when the distance falls below this [m]; in [0.001, 100]
  imu_stall_timeout_s: 0.05  # FLAG_IMU_STALE after this long without IMU [s]; in [0.001, 100]
  # FLAG_VELOCITY_STALE after this long without VELOCITY [s]
  velocity_stall_timeout_s: 0.2  # in [0.001, 100]
  # FLAG_HEADING_STALE after this long without HEADING [s]
  heading_stall_timeout_s: 0.2  # in [0.001, 100]
  # FLAG_TAG_STALE after this long without any TAG message [s]
  tag_stall_timeout_s: 0.3  # in [0.001, 100]
  # an IMU gap longer than this resets the filter (re-initialises) [s]
  imu_max_gap_s: 1.0  # in [0.001, 100]
  history_length_s: 0.5  # how far back delayed measurements can be fused [s]; in [0, 10]
  max_propagation_step_s: 0.01  # longer IMU intervals are sub-stepped [s]; in [0.0001, 0.1]

  # Camera pose on the body.
  camera_mount:
    q_bc: [0.5, -0.5, 0.5, -0.5]  # camera -> body rotation; [w, x, y, z], unit norm
    p_cb_b: [0.1, 0.0, 0.05]  # camera centre in B, p_b^{cb} [m]; each in [-10, 10]

controller:
  ocp:
    horizon: 20  # number of shooting intervals N [-]; integer in [1, 40]
    # interval length (N dt = 1 s; DESIGN §5: the paper's 0.5 s is a typo) [s]
    dt_s: 0.05  # in [0.005, 0.5]
    # perception objective L_p on/off (off reproduces the paper's "without perception" rows)
    perception_objective: true
    # the paper's world-aligned virtual camera and mission.gate_yaw_deg for every mission (the
    # landmark-frame objective is beyond the paper). Set here: left unset, the mission chooses
    # (controller::bestFormulation), and a gate reach would fly the landmark frame
    landmark_orientation_objective: false
    # the paper's world-aligned virtual camera for trajectories too (the heading camera is beyond
    # the paper; left unset, an orbit would fly it)
    heading_virtual_camera: false
    # Stage-cost weights: every term is Σ w r².
    weights:
      # visual-servoing weight on the rotation-compensated image error s_c* − s*, eq. (8)–(9), (x,
      # y); with q_s_scaling distance the residual is d·(s_c* − s*) [m] (image error × distance
      # ≈ lateral metres, the paper's dynamic Q_vs), so the unit is [1/m²]
      q_s: [1.0, 1.0]  # each in [0, 1e+06]
      # how the image error is scaled: × predicted d, × d*, or not
      q_s_scaling: distance  # one of distance | reference_distance | none
      q_d_per_m2: 1.0  # distance error (d − d*)² weight, eq. (8) [1/m²]; in [0, 1e+06]
      # perception weight on the real camera's image coordinates s_c = [n(q_cl)]_z, eq. (10) [-]
      q_p: [2.0, 2.0]  # each in [0, 1e+06]
      # velocity error v_w − v* weight, eq. (11) [s²/m²]
      q_v_s2_per_m2: [0.3, 0.3, 0.3]  # each in [0, 1e+06]
      # attitude error quatErrorVector(q_wb, q*) weight about the x, y, z axes of q*, eq. (11)
      # [1/rad²]
      q_q_per_rad2: [0.2, 0.2, 1.0]  # each in [0, 1e+06]
      r_thrust_s4_per_m2: 0.01  # input regulariser (c − c*)² [s⁴/m²]; in [1e-09, 1e+06]
      # input regulariser (ω_b − ω*)² [s²/rad²]
      r_omega_s2_per_rad2: [0.05, 0.05, 0.05]  # each in [1e-09, 1e+06]
      terminal_scale: 5.0  # factor on all state weights at the last node N [-]; in [0, 10000]
    thrust_min_m_s2: 2.0  # collective thrust lower bound c_min, eq. (12) [m/s²]; in [0, 50]
    thrust_max_m_s2: 16.0  # collective thrust upper bound c_max, eq. (12) [m/s²]; in [1, 100]
    # collective thrust held back below c_max (0: the paper commands up to c_max) [m/s²]
    thrust_reserve_m_s2: 0.0  # in [0, 50]
    # |ω_b| bounds per axis, eq. (12). Well inside what the vehicle can do: the model has no
    # rate-loop lag (t63 ≈ 58 ms in the simulator), and at 6 rad/s the plan's pitch/roll steps
    # overshoot so far that the vehicle flips (measured in the full-stack lockstep runs) [rad/s]
    omega_max_rad_s: [3.0, 3.0, 1.5]  # each in [0.1, 50]
    rate_lag_s: [0.0, 0.0, 0.0]  # the paper's model: rates follow the command at once [s]
    # hard FOV constraint s_min ≤ [n]_z ≤ s_max on the real camera (eq. (7)), written smoothly as
    # n_x − s_max,x n_z ≤ 0, s_min,x n_z − n_x ≤ 0 (same for y), plus n_z ≥ n_z_min;
    # normalised image coordinates (image edge: 1.19, 0.89). s_y is kept to 0.5 (DESIGN says 0.65):
    # the unmodelled rate lag makes the real pitch overshoot the plan by 0.14–0.16 in s_y when a
    # gate reach starts (full-stack lockstep, gate reach 3), which at 0.65 pushed the tag's upper
    # corners out of the image [-]
    s_max: [0.9, 0.5]  # each in [-5, 5]
    s_min: [-0.9, -0.5]  # lower FOV bound, see s_max [-]; each in [-5, 5]
    n_z_min: 0.1  # minimum optical-axis component of the bearing [-]; in [0, 0.99]

  # The NLopt solver (DESIGN §5: single shooting, exact gradients, one mconstraint).
  solver:
    algorithm: slsqp  # NLopt algorithm; one of slsqp | ccsaq | mma | auglag_slsqp | auglag_lbfgs
    # gauss_newton: optimise over z with U = U_warm + L⁻ᵀ z, L Lᵀ the Gauss–Newton Hessian at
    # the warm start, so the solver's initial identity Hessian is the Gauss–Newton one (input bounds
    # become linear inequality rows); none: optimise the inputs directly with box bounds
    preconditioner: gauss_newton  # one of gauss_newton | none
    # objective evaluations per warm-started solver run (0 = no cap) [-]
    maxeval: 16  # integer in [0, 100000]
    # evaluations of a cold-started run (the first solve, from hover): SQP iterates approach the
    # optimum from outside the FOV set and only feasible iterates are kept, so a cold start needs more
    # than a warm one (0 = no cap) [-]
    cold_maxeval: 200  # integer in [0, 100000]
    maxtime_s: 0.0  # wall-time cap per solve (0 = off, for deterministic runs) [s]; in [0, 10]
    ftol_rel: 1e-06  # relative objective tolerance [-]; in [0, 1]
    xtol_abs: 1e-05  # absolute step tolerance on the decision variables [-]; in [0, 1]
    fov_tolerance: 0.0001  # accepted FOV constraint violation (bearing units) [-]; in [0, 0.1]
    levenberg: 1e-06  # relative Levenberg term added to the Gauss–Newton Hessian [-]; in [0, 1]
    # constraint screening (the solver's dense QP costs grow with its row count): a FOV row of node k
    # is handed to NLopt when its value at the warm start's rollout is above −screen_fov_margin
    # (bearing units); every row at every node is verified after the solve and violated rows are added
    # for another run (at most screen_max_rounds runs, the last with every row). Only for warm starts
    # (shifted previous solutions); a negative margin hands all rows [-]
    screen_fov_margin: 0.2  # in [-1, 10]
    # same for the input-bound rows (Gauss–Newton preconditioner only): a bound row is handed when
    # the warm start is within this fraction of the input range from the bound [-]
    screen_bound_fraction: 0.25  # in [-1, 1]
    # solver runs per solve including re-runs with added rows [-]
    screen_max_rounds: 3  # integer in [1, 20]
    # move blocking of the correction to the warm start: block b holds the same input change over
    # move_blocks[b] consecutive intervals (lengths sum to ocp.horizon); the warm start keeps its
    # per-interval detail. Empty: one block per interval (no blocking). Fewer decision variables make
    # SLSQP's dense QP — O(rows · n²) per iteration — cheaper: the default's 40 variables
    # instead of 80 solve 3–5× faster with the same lockstep results (docs/results.md) [intervals]
    move_blocks: [1, 1, 1, 1, 2, 2, 2, 2, 4, 4]  # integers in [1, 1000]
    inner_maxeval: 30  # AUGLAG: evaluations of each inner solve [-]; integer in [1, 100000]
    # CCSAQ/MMA: cap on the iterations of the internal dual problem (NLopt's default, 100000, makes a
    # single outer iteration take seconds with 100+ constraints) [-]
    ccsa_dual_maxeval: 200  # integer in [1, 100000]
    # CCSAQ/MMA: inner (conservativeness) iterations per outer iteration (0 = NLopt default) [-]
    ccsa_inner_maxeval: 10  # integer in [0, 100000]
    # when the hard-FOV solve fails or ends infeasible, solve the same problem with the FOV constraint
    # as an exact L1 penalty (one slack per node) before falling back to the shifted previous plan
    # (PenaltyOcpSolver). Off by default: on the paper's infeasible 9.5 and 10 m/s trapezoids its
    # plans keep chasing a reference the thrust cannot follow where the shifted plan's failures hand
    # over to the failsafe, and twice as many trials flip (docs/results.md)
    penalty_fallback: false
    # ρ of the penalty: cost per unit of the worst FOV violation at each node (bearing units); exact
    # (the constrained optimum whenever one exists) once above the constraint's multipliers [-]
    fov_penalty_weight: 1000.0  # in [1, 1e+08]
    penalty_maxeval: 60  # objective evaluations of the penalty solve [-]; integer in [1, 100000]

  # What the controller is asked to do, as in a scenario file (whose mission section ./pcvpc fly
  # copies here); positions are relative to the landmark centre, the vehicle's position never enters.
  mission:
    # gate_reach: s*, d* fixed; trajectory: virtual-camera references along a trajectory;
    # reference_image: s*, d* from a detection, as in IBVS
    type: gate_reach  # one of gate_reach | trajectory | reference_image
    d_star_m: 2.0  # gate reach: reference distance [m]; in [0.1, 1000]
    # gate reach: reference virtual-camera image coordinates (in the landmark frame's virtual camera
    # with ocp.landmark_orientation_objective) [-]
    s_star: [0.0, 0.0]  # each in [-5, 5]
    # gate reach: reference heading, 0 faces +x_W (stored in radians as gate_yaw_rad) [deg]
    gate_yaw_deg: 0.0  # in [-180, 180] deg
    # arc: the `arc` section (circles too); waypoints: polyline through waypoints_l, heading towards
    # the landmark
    trajectory: arc  # one of arc | waypoints
    # Trajectory arc, relative to the landmark; the default is the paper's quarter circle (DESIGN
    # §7).
    arc:
      # arc centre relative to the landmark centre, horizontal (x_W, y_W) [m]
      centre_l: [0.0, 0.0]  # each in [-10000, 10000]
      height_m: 0.0  # arc altitude relative to the landmark centre [m]; in [-1000, 1000]
      radius_m: 8.0  # [m]; in [0.1, 1000]
      # start: angle of the position about the centre, from +x_W towards +y_W [deg]
      phi_start_deg: 135.0  # in [-720, 720] deg
      # end angle; passes alternate start → end → start; 360° apart is a full circle [deg]
      phi_end_deg: 225.0  # in [-720, 720] deg
      # landmark: face the landmark centre; fixed: keep heading_deg
      heading: landmark  # one of landmark | fixed
      heading_deg: 0.0  # reference heading for heading: fixed, 0 faces +x_W [deg]; in [-360, 360] deg
    # waypoints relative to the landmark centre, world axes, flat x0, y0, z0, x1, ... [m]
    waypoints_l: []  # each in [-10000, 10000]
    speed_mps: 8.0  # trajectory: peak reference speed [m/s]; in [0.01, 30]
    passes: 1  # trajectory: number of passes (an arc alternates direction) [-]; integer in [1, 1000]
    # trapezoid: fraction of the path used for each of speed-up and slow-down [-]
    ramp_fraction: 0.45  # in [0.01, 0.5]
    # trapezoid: the paper's (infeasible above ~9.09 m/s on its quarter circle); thrust_limited: the
    # minimum-time profile with thrust and heading rate within reference_limits, speed_mps as a cap
    speed_profile: trapezoid  # one of trapezoid | thrust_limited
    # thrust_limited: |specific thrust| ≤ thrust_max − margin; a trapezoid above that is reported
    # infeasible [m/s²]
    thrust_margin_m_s2: 1.0  # in [0, 50]
    # The vehicle the thrust-limited profile plans for.
    reference_limits:
      # c_max the profile plans for; at most the controller's ocp.thrust_max_m_s2 [m/s²]
      thrust_max_m_s2: 16.0  # in [1, 100]
      # linear drag / mass the profile plans for (the simulated vehicle: (0.05 + 0.10) N s/m / 1.5 kg)
      # [1/s]
      drag_per_s: 0.1  # in [0, 10]
      # heading rate bound of the profile; at most ocp.omega_max_rad_s z [rad/s]
      yaw_rate_max_rad_s: 1.5  # in [0.01, 20]
    # reference image: bearing of the tag in the real camera (loaded normalised) [-]
    ref_bearing_c: [0.0, 0.0, 1.0]  # each in [-1, 1]
    ref_distance_m: 2.0  # reference image: distance at the reference image [m]; in [0.1, 1000]
    # reference image: attitude at which it was taken
    ref_q_wb: [1.0, 0.0, 0.0, 0.0]  # [w, x, y, z], unit norm

  # When the controller declares MODE_FAILSAFE; the autopilot then levels, holds zero vertical speed
  # and lands on its own attitude estimate.
  failsafe:
    # the estimator flags velocity and heading both stale for longer than this → MODE_FAILSAFE (with
    # one of them the estimate stays observable; without both, velocity and yaw drift on the IMU
    # alone) [s]
    velocity_heading_stale_s: 0.5  # in [0, 60]
    # this many consecutive failed solves (each publishing the previous plan shifted again) →
    # MODE_FAILSAFE [-]
    max_solver_failures: 5  # integer in [1, 1000]
    # the estimate's tilt (thrust axis from vertical) above this → MODE_FAILSAFE: a plan that tilts
    # so far chases a reference the thrust cannot follow (at c_max = 16 m/s² no tilt beyond 52°
    # holds altitude) and flips the vehicle at 80°; the autopilot levels it; clears 10° below. 180
    # (the default) disables it: at 70° it halves the flips on the paper's infeasible 9.5 / 10 m/s
    # trapezoids but fails an estimator restart the vehicle rides out at 75.8° (docs/results.md)
    # [deg]
    max_tilt_deg: 180.0  # in [10, 180]

  # When the mission clock starts: once the estimator has converged and the first cold solve
  # succeeded; until then MODE_IDLE (the autopilot hovers).
  arming:
    # arm when the estimate's roll and pitch 1σ are both below this (with a valid feature, no
    # estimator flag set, and the first cold solve succeeded) [deg]
    max_attitude_sigma_deg: 0.35  # in [0.001, 180]

  # Must equal the estimator's / the vehicle's mount.
  camera_mount:
    q_bc: [0.5, -0.5, 0.5, -0.5]  # camera -> body rotation; [w, x, y, z], unit norm
    p_cb_b: [0.1, 0.0, 0.05]  # camera centre in B, p_b^{cb} [m]; each in [-10, 10]
  max_solve_rate_hz: 50.0  # solves at most this often (on STATE_ESTIMATE) [Hz]; in [0.1, 1000]
  playback_rate_hz: 20.0  # CONTROL playback rate [Hz]; in [1, 1000]
  # no new estimate for this long since the last one arrived → MODE_FAILSAFE [s]
  stale_timeout_s: 0.2  # in [0.001, 10]
  # start each plan at the next playback tick, propagating the estimate there with the command held
  # meanwhile (compensates estimate latency and the playback phase; without it a plan solved between
  # ticks is played up to one tick late and can leave the FOV between nodes)
  compensate_playback_delay: true
  # publish a fresh plan's first input as soon as it is solved (the plan then starts at the solve
  # time; the playback continues from it); lowers image → command latency
  publish_on_solve: true
  # solve on an estimate that carries a newer fused image even within the max_solve_rate_hz period
  solve_on_new_image: true
  # with publish_on_solve: start the plan where the solve will end, not where it begins — the
  # estimate is propagated (command held) over the previous solve's measured duration, capped at
  # max_predicted_solve_s. Without it a slow solve's plan is played from its second or third interval,
  # the vehicle meanwhile flies the old command, and the next warm start is off (seen as 30–66 ms
  # solves at the start of a gate reach). Real-time runs only: the lockstep runner and log replay
  # model compute time as input delay and turn it off (wall-clock dependent)
  predict_solve_time: true
  max_predicted_solve_s: 0.1  # cap on that prediction [s]; in [0, 1]
  # after a failsafe (and when resuming a mission), restart a trajectory's reference at the vehicle's
  # place on the path, as the feature and attitude estimates give it, never before the failsafe began
  # nor past the running mission clock; without it the reference runs on while the autopilot holds and
  # is metres ahead when plans resume
  resync_mission_clock: true
  # a controller that starts within this time of its predecessor's last mission checkpoint (same
  # mission) resumes that mission instead of arming afresh; 0 never resumes [s]
  resume_max_gap_s: 2.0  # in [0, 60]
