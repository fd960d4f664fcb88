# Quarter circle at 8 m/s, three passes (one Table II trial; the built-in is
# `--scenario quarter_circle --speed 8 --passes 3`). Start at rest at the arc start
# (centre (6, 0, 3), r = 8 m, phi = 135 deg), facing the centre (yaw -45 deg).
name: quarter_circle_8mps
duration_s: 10.9535                   # 3 passes x 2.98451 s + 2 s; see builtinScenario()
seed: 1
initial:
  p_w: [0.343146, 5.656854, 3.0]
  yaw_deg: -45.0
landmark:
  p_w: [6.0, 0.0, 3.0]
mission:
  type: quarter_circle
  speed_mps: 8.0
  passes: 3
