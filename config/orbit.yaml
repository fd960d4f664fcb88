# Orbits around a landmark (pcvpc_experiment orbit, scenario orbit_post): the visual-servoing error
# in a virtual camera level with the reference heading (controller/README.md), which stays defined
# all around the landmark; every other key keeps its built-in default. A stack file: pass it with
# --config to pcvpc_lockstep / pcvpc_experiment.
controller:
  ocp:
    heading_virtual_camera: true
