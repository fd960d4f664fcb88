# Velocity-attitude-feature estimator (estimator/include/pcvpc/estimator/estimator_params.hpp).
# Keys equal the params struct's field names; units are in the names. These are the built-in
# defaults (a test checks that this file and the defaults agree).

publish_rate_hz: 100.0                 # STATE_ESTIMATE rate [Hz]
publish_on_tag: true                  # also publish right after each fused TAG detection (low latency)

# IMU noise, ADIS16448-like (DESIGN §6)
gyro_noise_rad_s_sqrt_hz: 3.39e-4      # [rad/s/sqrt(Hz)]
gyro_bias_rw_rad_s2_sqrt_hz: 3.9e-5    # [rad/s^2/sqrt(Hz)]
accel_noise_m_s2_sqrt_hz: 4.0e-3       # [m/s^2/sqrt(Hz)]
accel_bias_rw_m_s3_sqrt_hz: 6.0e-3     # [m/s^3/sqrt(Hz)]
gyro_max_rad_s: 35.0                   # larger |gyro| rejected [rad/s]
accel_max_m_s2: 160.0                  # larger |accel| rejected [m/s^2]

# Aiding measurements (message sigma is used when > 0)
velocity_sigma_m_s: 0.05               # [m/s]
heading_sigma_rad: 0.01745             # [rad]
tag_bearing_sigma_rad: 0.0026          # detection bearing noise per axis [rad]
tag_distance_sigma_rel: 0.015          # detection distance noise, relative [-]
tag_distance_sigma_min_m: 0.005        # floor [m]
feature_bearing_rw_rad_sqrt_s: 0.002   # feature process noise [rad/sqrt(s)]
feature_distance_rw_rel_sqrt_s: 0.005  # feature process noise, relative [1/sqrt(s)]
tag_corrects_navigation: true          # false: Schmidt update (detections correct the feature only)

# Initialisation
init_accel_samples: 20                 # IMU samples averaged for roll/pitch [-]
init_sigma_v_m_s: 0.1                  # [m/s]
init_sigma_roll_pitch_rad: 0.1         # [rad]
init_sigma_yaw_rad: 0.05               # [rad]
init_sigma_gyro_bias_rad_s: 0.01       # [rad/s]
init_sigma_accel_bias_m_s2: 0.2        # [m/s^2]

# Mahalanobis gating (squared distance thresholds)
gate_chi2_velocity: 16.27              # chi2(3), 99.9 %
gate_chi2_heading: 10.83               # chi2(1), 99.9 %
gate_chi2_tag: 16.27                   # chi2(3), 99.9 %
gate_max_consecutive_rejections: 10    # then the next VELOCITY/HEADING is fused ungated
tag_max_consecutive_outliers: 5        # then the next detection re-initialises the feature

# Feature bookkeeping
feature_lost_age_s: 1.0                # lost this long after the last fused image [s]
feature_max_sigma_rad: 0.5             # dropped when the bearing sigma exceeds this [rad]
min_distance_m: 0.1                    # dropped below this distance [m]

# Timing
imu_stall_timeout_s: 0.05              # FLAG_IMU_STALE [s]
velocity_stall_timeout_s: 0.2          # FLAG_VELOCITY_STALE [s]
heading_stall_timeout_s: 0.2           # FLAG_HEADING_STALE [s]
tag_stall_timeout_s: 0.3               # FLAG_TAG_STALE [s]
imu_max_gap_s: 1.0                     # longer IMU gap resets the filter [s]
history_length_s: 0.5                  # delayed measurements fusable this far back [s]
max_propagation_step_s: 0.01           # longer IMU intervals are sub-stepped [s]

camera_mount:
  q_bc: [0.5, -0.5, 0.5, -0.5]         # camera -> body (w, x, y, z)
  p_cb_b: [0.10, 0.0, 0.05]            # camera centre in B [m]
