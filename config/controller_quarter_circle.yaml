# PCVPC controller flying the paper's quarter circle (DESIGN §7): centre = landmark (6, 0, 3),
# r = 8 m, ±45° about the gate normal, heading towards the centre, trapezoidal profile, three
# passes (one Table II trial). Other keys: defaults of config/controller.yaml.
mission:
  type: trajectory
  trajectory: quarter_circle
  landmark_p_w: [6.0, 0.0, 3.0]
  speed_mps: 8.0
  passes: 3
  ramp_fraction: 0.45
# Table II "without perception objective": add
# ocp:
#   perception_objective: false
