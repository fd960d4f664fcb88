# Experiments (label `experiments`): the visual-prediction study against point kinematics, and
# every experiment of pcvpc_experiment in a reduced form (outputs parse; a failing flight is reported
# as failed). The flight evaluator and the latency analysis (label `core`) on hand-made streams.
pcvpc_add_test(NAME experiments_unit_tests LABEL experiments
  SOURCES visual_prediction_test.cpp
  LIBS pcvpc_experiments
  TIMEOUT 120)

pcvpc_add_test(NAME experiments_evaluation_tests LABEL core
  SOURCES evaluator_test.cpp latency_test.cpp fastest_arc_test.cpp
  LIBS pcvpc_experiments)

pcvpc_add_test(NAME experiments_cli_tests LABEL experiments
  SOURCES experiments_cli_test.cpp
  LIBS pcvpc_params
  TIMEOUT 300)
add_dependencies(experiments_cli_tests pcvpc_experiment)
