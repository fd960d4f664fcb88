# A 3-gate slalom: gates about 8 m apart along +x_W, alternately 1.5 m left and right, yawed
# +30°, -30°, +30° and 1 m apart in height, each with its own tag36h11 id. L of each landmark is
# the centre of its gate opening (z_L = the gate normal, pointing away from the approach side);
# the 0.8 m tag (1.0 m board) sits on a panel centred 0.6 m above the top bar, in the gate plane
# (y_L points down, so "above" is -y_L: 1.9 / 2 + 0.6 = 1.55 m). A 0.8 m tag gives ≥ 24 px
# (quad_decimate 2 detects it) up to 8.9 m with the default camera (f = 268.5 px).
# The mission is a gate reach of the first gate's tag (d* = 2 m, on its normal);
# mission.landmark_order is the order in which the gates are visited.
name: slalom_3_gates
duration_s: 20.0
seed: 1
initial:
  p_w: [-2.0, 0.0, 3.0]
  v_w: [0.0, 0.0, 0.0]
  yaw_deg: 0.0
landmarks:
  - name: gate_1
    p_w: [6.0, 1.5, 2.5]
    q_wl: [0.612372, -0.612372, 0.353553, -0.353553]   # yaw +30° ⊗ the upright gate facing -x_W
    gate: {inner_m: 1.5, outer_m: 1.9}
    tags:
      - {id: 1, size_m: 0.8, p_l: [0.0, -1.55, 0.0], q_lt: [1.0, 0.0, 0.0, 0.0]}
  - name: gate_2
    p_w: [13.5, -1.5, 3.5]
    q_wl: [0.353553, -0.353553, 0.612372, -0.612372]   # yaw -30°
    gate: {inner_m: 1.5, outer_m: 1.9}
    tags:
      - {id: 2, size_m: 0.8, p_l: [0.0, -1.55, 0.0], q_lt: [1.0, 0.0, 0.0, 0.0]}
  - name: gate_3
    p_w: [21.0, 1.5, 2.5]
    q_wl: [0.612372, -0.612372, 0.353553, -0.353553]   # yaw +30°
    gate: {inner_m: 1.5, outer_m: 1.9}
    tags:
      - {id: 3, size_m: 0.8, p_l: [0.0, -1.55, 0.0], q_lt: [1.0, 0.0, 0.0, 0.0]}
mission:
  landmark_order: [gate_1, gate_2, gate_3]
  type: gate_reach
  d_star_m: 2.0
  s_star: [0.0, 0.0]
  gate_yaw_deg: 30.0                 # reference heading: along gate_1's normal
bounds:
  min_altitude_m: 0.3
  max_distance_m: 40.0
  max_tilt_deg: 80.0
  stop_on_failure: true
