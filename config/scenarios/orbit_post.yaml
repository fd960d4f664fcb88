# Orbit a landmark that is a bundle of tags: a square post 1.25 m wide and tall whose four faces
# each carry a 1.0 m tag36h11 tag (ids 20..23, the board with its white border covers the face),
# centred 3 m above the ground. L is the centre of the post (default orientation: z_L = +x_W, y_L
# down); tag T_i faces outwards through the middle of face i (printed side along -z_T, see
# sim/renderer.hpp), T_i = L rotated about y_L (vertical) by 0°, 90°, 180°, -90°:
#   id 20: p_l (0, 0, -0.625), faces -z_L (-x_W, the start side)
#   id 21: p_l (-0.625, 0, 0), faces -x_L (+y_W)
#   id 22: p_l (0, 0, 0.625),  faces +z_L (+x_W)
#   id 23: p_l (0.625, 0, 0),  faces +x_L (-y_W)
# `bundle: true`: perception measures the post as one landmark (runner::perceptionFor),
# so the feature is the centre of the post from whichever faces are in view.
# The mission: one full circle (trajectory: orbit) of r = 6 m, 1.5 m above the post's centre,
# facing the centre, with the thrust-limited speed profile capped at 6 m/s.
name: orbit_post
seed: 1
initial:
  at_path_start: true
landmarks:
  - name: post
    p_w: [6.0, 0.0, 3.0]
    q_wl: [0.5, -0.5, 0.5, -0.5]
    bundle: true                   # one landmark measured from every face in view
    tags:
      - {id: 20, size_m: 1.0, p_l: [0.0, 0.0, -0.625], q_lt: [1.0, 0.0, 0.0, 0.0]}
      - {id: 21, size_m: 1.0, p_l: [-0.625, 0.0, 0.0], q_lt: [0.707107, 0.0, 0.707107, 0.0]}
      - {id: 22, size_m: 1.0, p_l: [0.0, 0.0, 0.625], q_lt: [0.0, 0.0, 1.0, 0.0]}
      - {id: 23, size_m: 1.0, p_l: [0.625, 0.0, 0.0], q_lt: [0.707107, 0.0, -0.707107, 0.0]}
mission:
  type: trajectory
  trajectory: orbit
  orbit_radius_m: 6.0
  orbit_height_m: 1.5              # above the post's centre
  orbit_turns: 1
  orbit_start_deg: 180.0           # on the -x_W side, in front of tag 20
  orbit_direction: clockwise
  speed_mps: 6.0
  passes: 1
  speed_profile: thrust_limited
  thrust_margin_m_s2: 3.0
  reference_limits: {thrust_max_m_s2: 16.0, drag_per_s: 0.1, yaw_rate_max_rad_s: 1.5}
