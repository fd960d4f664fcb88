# The quarter circle flown as fast as the vehicle can: the minimum-time speed profile with the
# specific thrust (drag included) within thrust_max − margin and the heading rate within its
# bound, three passes. Beyond the paper (DESIGN §10): the paper's trapezoid needs more than
# c_max = 16 m/s² above 9.09 m/s.
name: quarter_circle_thrust_limited
seed: 1
initial:
  at_path_start: true
landmark:
  p_w: [6.0, 0.0, 3.0]
  q_wl: [0.5, -0.5, 0.5, -0.5]
mission:
  type: trajectory
  trajectory: arc
  arc: {centre_l: [0.0, 0.0], height_m: 0.0, radius_m: 8.0, phi_start_deg: 135.0, phi_end_deg: 225.0}
  speed_mps: 12.0                    # a cap the thrust limit stays below
  passes: 3
  speed_profile: thrust_limited
  thrust_margin_m_s2: 3.0            # 2.54 s per pass, 1.22 × the point-mass minimum (2.086 s)
  reference_limits: {thrust_max_m_s2: 16.0, drag_per_s: 0.1, yaw_rate_max_rad_s: 1.5}
