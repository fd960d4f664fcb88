# The paper's quarter circle (Table II, DESIGN §7): an 8 m arc around the landmark from 135° to
# 225° at its height, facing the landmark, with a trapezoidal speed profile accelerating over 45 %
# of the arc. Speed and passes are what the experiments sweep (`--speed`, `--passes`).
name: quarter_circle
seed: 1
initial:
  at_path_start: true                # at rest at the arc start, facing the landmark
landmark:
  p_w: [6.0, 0.0, 3.0]
  q_wl: [0.5, -0.5, 0.5, -0.5]       # tag upright, facing -x_W
mission:
  type: trajectory
  trajectory: arc
  arc:
    centre_l: [0.0, 0.0]             # centred on the landmark
    height_m: 0.0
    radius_m: 8.0
    phi_start_deg: 135.0
    phi_end_deg: 225.0
    heading: landmark
  speed_mps: 8.0
  passes: 1
  ramp_fraction: 0.45
