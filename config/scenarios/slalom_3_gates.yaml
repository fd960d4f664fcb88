# A 3-gate slalom: gates 8 m apart on a line along +x_W, yawed +30°, -30°, +30° about +z_W and
# 1 m apart in height, each with its own tag36h11 id, so that the path through the openings along
# the normals weaves left and right of the line. L of each landmark is the centre of its gate
# opening (z_L = the gate normal, pointing away from the approach side); the 0.8 m tag (1.0 m
# board) sits on a panel centred 0.6 m above the top bar, in the gate plane (y_L points down, so
# "above" is -y_L: 1.9 / 2 + 0.6 = 1.55 m). A 0.8 m tag gives ≥ 24 px (quad_decimate 2 detects
# it) up to 8.9 m with the default camera (f = 268.5 px). The start is 7 m before gate_1 on its
# normal, facing it.
# The mission is the gate sequence (trajectory: gates): through each opening along its normal in
# landmark_order, thrust-limited speed profile capped at speed_mps; the course map (course_*) is
# derived from `landmarks`. Flown with the landmark-frame objective, a gate sequence's formulation
# (controller::bestFormulation).
name: slalom_3_gates
seed: 1
initial:
  p_w: [-0.062, -3.5, 3.0]
  v_w: [0.0, 0.0, 0.0]
  yaw_deg: 30.0
landmarks:
  - name: gate_1
    p_w: [6.0, 0.0, 2.5]
    q_wl: [0.612372, -0.612372, 0.353553, -0.353553]   # yaw +30° ⊗ the upright gate facing -x_W
    gate: {inner_m: 1.5, outer_m: 1.9}
    tags:
      - {id: 1, size_m: 0.8, p_l: [0.0, -1.55, 0.0], q_lt: [1.0, 0.0, 0.0, 0.0]}
  - name: gate_2
    p_w: [14.0, 0.0, 3.5]
    q_wl: [0.353553, -0.353553, 0.612372, -0.612372]   # yaw -30°
    gate: {inner_m: 1.5, outer_m: 1.9}
    tags:
      - {id: 2, size_m: 0.8, p_l: [0.0, -1.55, 0.0], q_lt: [1.0, 0.0, 0.0, 0.0]}
  - name: gate_3
    p_w: [22.0, 0.0, 2.5]
    q_wl: [0.612372, -0.612372, 0.353553, -0.353553]   # yaw +30°
    gate: {inner_m: 1.5, outer_m: 1.9}
    tags:
      - {id: 3, size_m: 0.8, p_l: [0.0, -1.55, 0.0], q_lt: [1.0, 0.0, 0.0, 0.0]}
mission:
  landmark_order: [gate_1, gate_2, gate_3]
  type: trajectory
  trajectory: gates
  speed_profile: thrust_limited
  speed_mps: 4.0
  thrust_margin_m_s2: 5.0            # the profile plans for |f| ≤ c_max − 5 m/s²
  fov_release_margin: 0.25           # the passage is released where the reference's tag is 0.25 inside the FOV bound
bounds:
  min_altitude_m: 0.3
  max_distance_m: 40.0
  max_tilt_deg: 80.0
  stop_on_failure: true
