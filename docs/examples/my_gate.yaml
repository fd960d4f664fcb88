# A flight of its own: a gate yawed 25°, approached from the side. Everything the flight needs is
# in this file; fly it with `./pcvpc fly docs/examples/my_gate.yaml` (real time) or
# `build/bin/pcvpc_lockstep docs/examples/my_gate.yaml` (deterministic, faster than real time).
name: my_gate
duration_s: 12.0
seed: 7
initial:
  p_w: [-1.5, -2.5, 2.5]        # world position [m]: the sim's, never the controller's
  yaw_deg: 15.0
landmark:
  p_w: [6.0, 0.0, 3.0]
  q_wl: [0.596368, -0.596368, 0.379928, -0.379928]   # upright, turned 25° about z_W
mission:
  type: gate_reach
  d_star_m: 2.0                 # come to rest 2 m in front of the tag, on its normal,
  s_star: [0.0, 0.0]            # with the tag centred in the image
vehicle:                        # set once for the sim, the estimator and the controller
  camera_mount: {p_cb_b: [0.10, 0.0, 0.05]}   # or q_bc, or uptilt_deg
  mass_kg: 1.5
  rotor_max_thrust_n: 6.0
  thrust_max_m_s2: 16.0
# Per-node overrides of any other key: controller:, estimator:, perception:, sim:
