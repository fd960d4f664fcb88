# A 4-gate loop: four gates on a ring around (6, 6) m, each facing the direction of travel of a
# counter-clockwise lap (yawed 0°, 90°, 180°, -90° about +z_W), about 8.5 m apart, heights 3 and
# 3.5 m alternating, each with its own tag36h11 id. As in slalom_3_gates, L of each landmark is
# the centre of its gate opening (z_L = the gate normal, pointing away from the approach side) and
# the 0.8 m tag sits on a panel centred 0.6 m above the top bar (p_l = -1.55 m along y_L).
# The mission is the gate sequence (trajectory: gates): one lap through the openings along their
# normals in landmark_order, thrust-limited speed profile capped at speed_mps; the course map
# (course_*) is derived from `landmarks`. Flown with the landmark-frame objective, a gate
# sequence's formulation (controller::bestFormulation).
name: loop_4_gates
seed: 1
initial:
  p_w: [-2.0, 0.0, 3.0]
  v_w: [0.0, 0.0, 0.0]
  yaw_deg: 0.0
landmarks:
  - name: gate_1
    p_w: [6.0, 0.0, 3.0]
    q_wl: [0.5, -0.5, 0.5, -0.5]                 # yaw 0°: the upright gate facing -x_W
    gate: {inner_m: 1.5, outer_m: 1.9}
    tags:
      - {id: 11, size_m: 0.8, p_l: [0.0, -1.55, 0.0], q_lt: [1.0, 0.0, 0.0, 0.0]}
  - name: gate_2
    p_w: [12.0, 6.0, 3.5]
    q_wl: [0.707107, -0.707107, 0.0, 0.0]        # yaw 90°
    gate: {inner_m: 1.5, outer_m: 1.9}
    tags:
      - {id: 12, size_m: 0.8, p_l: [0.0, -1.55, 0.0], q_lt: [1.0, 0.0, 0.0, 0.0]}
  - name: gate_3
    p_w: [6.0, 12.0, 3.0]
    q_wl: [0.5, -0.5, -0.5, 0.5]                 # yaw 180°
    gate: {inner_m: 1.5, outer_m: 1.9}
    tags:
      - {id: 13, size_m: 0.8, p_l: [0.0, -1.55, 0.0], q_lt: [1.0, 0.0, 0.0, 0.0]}
  - name: gate_4
    p_w: [0.0, 6.0, 3.5]
    q_wl: [0.0, 0.0, 0.707107, -0.707107]        # yaw -90°
    gate: {inner_m: 1.5, outer_m: 1.9}
    tags:
      - {id: 14, size_m: 0.8, p_l: [0.0, -1.55, 0.0], q_lt: [1.0, 0.0, 0.0, 0.0]}
mission:
  landmark_order: [gate_1, gate_2, gate_3, gate_4]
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
