# Flights beyond the paper: gate reach in the landmark frame (controller/README.md). Every other key
# keeps its built-in default; scenario files cannot carry controller keys, so pass this file with
# --config to pcvpc_experiment (a stack file: one section per component).
controller:
  ocp:
    landmark_orientation_objective: true
