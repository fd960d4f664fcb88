# Gate reaching, paper Table I start 5: hovering 8 m in front of the landmark plane, 6 m towards -y_W,
# yawed 30°; goal: the tag centred (s* = 0) at d* = 2 m.
name: gate_reach_5
duration_s: 20.0
seed: 5
initial:
  p_w: [-2.0, -6.0, 3.0]
  v_w: [0.0, 0.0, 0.0]
  yaw_deg: 30.0
landmark:
  p_w: [6.0, 0.0, 3.0]
  q_wl: [0.5, -0.5, 0.5, -0.5]       # tag upright, facing -x_W (the start area)
mission:
  type: gate_reach
  d_star_m: 2.0
  s_star: [0.0, 0.0]
  gate_yaw_deg: 0.0                  # reference heading: facing +x_W, the tag's normal
bounds:
  min_altitude_m: 0.3
  max_distance_m: 40.0
  max_tilt_deg: 80.0
  stop_on_failure: true
