# The paper's fixed-heading circle (Fig. 7): one full turn of r = 4 m centred 6 m in front of the
# landmark, at its height, clockwise seen from above from the point farthest from the landmark,
# with the heading fixed towards the landmark plane (0, +x_W): the tag stays in view only through
# the perception terms.
name: circle_fixed_heading
seed: 1
initial:
  at_path_start: true                # at rest at (-4, 0, 3) relative to the world, heading 0
landmark:
  p_w: [6.0, 0.0, 3.0]
  q_wl: [0.5, -0.5, 0.5, -0.5]
mission:
  type: trajectory
  trajectory: arc
  arc:
    centre_l: [-6.0, 0.0]
    height_m: 0.0
    radius_m: 4.0
    phi_start_deg: 180.0
    phi_end_deg: -180.0
    heading: fixed
    heading_deg: 0.0
  speed_mps: 2.0
  passes: 1
  ramp_fraction: 0.15
