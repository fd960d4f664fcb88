# Simulator parameters (sim/include/pcvpc/sim/sim_params.hpp): 3DR-Iris-like defaults of DESIGN §6.
# Every key is optional (the in-class default is the value shown); unknown keys are rejected.
physics_hz: 1000                 # RK4 + rate loop [Hz]; 1e6 / physics_hz must be an integer

vehicle:
  mass_kg: 1.5
  inertia_kg_m2: [0.035, 0.046, 0.098]   # principal diag(Jxx, Jyy, Jzz)
  arm_length_m: 0.25                     # X frame, rotors at ±45°
  gravity_mps2: 9.81
  body_drag_n_s_m: [0.05, 0.05, 0.10]    # linear body drag F_b = -D v_air_b
  rotor_drag_n_s_m: 0.10                 # rotor-plane drag at hover, scaled by mean sqrt(T/T_hover)
  ground_clearance_m: 0.10               # body-origin height when resting on the ground
  max_touchdown_speed_mps: 1.0           # faster = crash (run fails)
  max_touchdown_tilt_deg: 30.0

motors:
  max_thrust_n: 6.0                      # per rotor (thrust/weight 1.63, c_max 16 m/s^2)
  min_thrust_n: 0.0
  tau_up_s: 0.0125
  tau_down_s: 0.025
  torque_coeff_m: 0.06                   # reaction torque per thrust [N m / N]

rate_control:                            # alpha = P e + I ∫e - D dω/dt (on measurement); tau = J alpha + ω×Jω
  p_1_s: [20.0, 20.0, 8.0]
  i_1_s2: [10.0, 10.0, 4.0]
  d: [0.05, 0.05, 0.0]
  d_cutoff_hz: 30.0
  i_limit_rad_s2: [20.0, 20.0, 10.0]
  gyroscopic_feedforward: true

command:
  timeout_s: 0.2                         # no CONTROL for longer -> hover, then land
  thrust_min_mps2: 0.0                   # commands outside these limits are rejected (counted)
  thrust_max_mps2: 30.0
  rate_max_rad_s: 15.0
  failsafe_hover_s: 2.0
  failsafe_descent_mps: 0.5
  attitude_gain_1_s: 6.0
  vertical_speed_gain_1_s: 3.0

sensors:
  noise_enabled: true
  imu_hz: 200.0
  imu_latency_s: 0.0
  gyro_noise_density_rad_s_sqrt_hz: 3.39e-4   # ADIS16448
  gyro_random_walk_rad_s2_sqrt_hz: 3.9e-5
  gyro_turn_on_bias_sigma_rad_s: 0.005
  accel_noise_density_m_s2_sqrt_hz: 4.0e-3
  accel_random_walk_m_s3_sqrt_hz: 6.0e-3
  accel_turn_on_bias_sigma_m_s2: 0.05
  velocity_hz: 50.0
  velocity_latency_s: 0.0
  velocity_sigma_mps: 0.05
  heading_hz: 50.0
  heading_latency_s: 0.0
  heading_sigma_deg: 1.0
  camera_hz: 30.0
  camera_latency_s: 0.0
  truth_hz: 100.0
  status_hz: 10.0

camera:                                  # model::CameraIntrinsics (DESIGN §2)
  width_px: 640
  height_px: 480
  fx_px: 268.5
  fy_px: 268.5
  cx_px: 319.5
  cy_px: 239.5
  distortion: [0.0, 0.0, 0.0, 0.0, 0.0]  # plumb-bob k1 k2 p1 p2 k3

camera_mount:                            # model::CameraMount: forward-looking
  q_bc: [0.5, -0.5, 0.5, -0.5]
  p_cb_b: [0.10, 0.0, 0.05]

render:                                  # sim::RenderParams
  tag_family: tag36h11
  tag_id: 0
  tag_size_m: 1.0                        # black-border edge (AprilTag tagsize)
  gate_outer_m: 2.0
  gate_bar_m: 0.2
  sky_level_dn: 200.0
  ground_level_dn: 90.0
  gate_level_dn: 60.0
  tag_black_level_dn: 20.0
  tag_white_level_dn: 240.0
  tag_back_level_dn: 150.0
  exposure_gain: 1.0
  exposure_offset_dn: 0.0
  noise_sigma_dn: 0.0
  blur_sigma_px: 0.0
  near_plane_m: 0.05
