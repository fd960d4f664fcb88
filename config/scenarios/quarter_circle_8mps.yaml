# One Table II trial: the quarter circle at 8 m/s, three passes (the same flight as
# `quarter_circle --speed 8 --passes 3`), written out as a file to copy and edit.
name: quarter_circle_8mps
seed: 1
initial:
  at_path_start: true                # (0.343, 5.657, 3), facing the landmark (yaw -45°)
landmark:
  p_w: [6.0, 0.0, 3.0]
mission:
  type: trajectory
  trajectory: arc
  arc: {centre_l: [0.0, 0.0], height_m: 0.0, radius_m: 8.0, phi_start_deg: 135.0, phi_end_deg: 225.0}
  speed_mps: 8.0
  passes: 3
