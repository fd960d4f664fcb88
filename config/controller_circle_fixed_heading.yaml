# PCVPC controller on the paper's fixed-heading circle (Fig. 5): centre (0, 0, 3), r = 4 m,
# reference heading 0; the perception objective turns the vehicle towards the gate.
mission:
  type: trajectory
  trajectory: circle_fixed_heading
  landmark_p_w: [6.0, 0.0, 3.0]
  speed_mps: 2.0
