# Gate reaching from straight ahead with injected faults: 5 % random frame drops, the tag hidden
# for 0.3 s, a black camera for 0.2 s, and a 1 s velocity-sensor dropout.
name: gate_reach_3_faults
duration_s: 20.0
seed: 33
initial:
  p_w: [-2.0, 0.0, 3.0]
  yaw_deg: 0.0
mission:
  type: gate_reach
  d_star_m: 2.0
faults:
  frame_drop_probability: 0.05
  occlusions:
    - {t0_s: 4.0, t1_s: 4.3, mode: tag}
    - {t0_s: 7.0, t1_s: 7.2, mode: blank}
  dropouts:
    - {stream: velocity, t0_s: 9.0, t1_s: 10.0}
