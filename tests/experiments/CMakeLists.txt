# Experiments (label `experiments`): the visual-prediction study against point kinematics, and
# every experiment of pcvpc_experiment in a reduced form (outputs parse; a failing flight is reported
# as failed), and campaign shards merged against the unsharded run (shards_test.sh). The latency
# analysis (label `core`) on hand-made streams, trial records bit for bit; the point-mass bounds
# against closed forms. The flight evaluator's own tests are in tests/evaluation/.
pcvpc_add_test(NAME experiments_unit_tests LABEL experiments
  SOURCES visual_prediction_test.cpp
  LIBS pcvpc_experiments
  TIMEOUT 120)

pcvpc_add_test(NAME experiments_evaluation_tests LABEL core
  SOURCES latency_test.cpp fastest_arc_test.cpp trial_record_test.cpp course_bound_test.cpp
    experiment_stack_test.cpp
  LIBS pcvpc_experiments)

# Gates at any pose (lockstep flights): the landmark-frame objective against the paper's.
pcvpc_add_test(NAME experiments_gate_any_pose_tests LABEL experiments
  SOURCES gate_any_pose_test.cpp
  LIBS pcvpc_experiments
  TIMEOUT 600)

# The fastest quarter circle's headline row (lockstep flights, tilted camera).
pcvpc_add_test(NAME experiments_fastest_arc_tests LABEL experiments
  SOURCES fastest_arc_flight_test.cpp
  LIBS pcvpc_experiments
  TIMEOUT 600)

# The landmark hidden for good at the fastest point of every mission type (lockstep flights): the
# controller's velocity hold stops the vehicle within the braking bound and lands it.
pcvpc_add_test(NAME experiments_stop_tests LABEL experiments
  SOURCES stop_anywhere_test.cpp
  LIBS pcvpc_experiments
  TIMEOUT 600)

# Table II's 10 m/s row with the perception objective (lockstep flights).
pcvpc_add_test(NAME experiments_success_rate_tests LABEL experiments
  SOURCES success_rate_flight_test.cpp
  LIBS pcvpc_experiments
  TIMEOUT 600)

# Gate reach under heading error (bias, dropout; lockstep flights): landmark frame vs paper.
pcvpc_add_test(NAME experiments_heading_error_tests LABEL experiments
  SOURCES heading_error_test.cpp
  LIBS pcvpc_experiments
  TIMEOUT 300)

pcvpc_add_test(NAME experiments_cli_tests LABEL experiments
  SOURCES experiments_cli_test.cpp
  LIBS pcvpc_params
  TIMEOUT 300)
add_dependencies(experiments_cli_tests pcvpc_experiment)

# Campaign shards (pcvpc_experiment --shard I/N and merge, tools/cluster/parallel.sh and
# slurm.sbatch): merged shards give the unsharded run's results byte for byte; bad shards and bad
# --shard values are refused. `reference` runs the unsharded campaigns the others compare with.
add_test(NAME experiments.shards_reference
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/shards_test.sh reference ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(experiments.shards_reference PROPERTIES LABELS experiments TIMEOUT 300
  FIXTURES_SETUP shards_reference)
foreach(mode merge errors parallel slurm)
  add_test(NAME experiments.shards_${mode}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/shards_test.sh ${mode} ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  set_tests_properties(experiments.shards_${mode} PROPERTIES LABELS experiments TIMEOUT 300
    FIXTURES_REQUIRED shards_reference)
endforeach()

# Gate sequences (lockstep flights): slalom and loop through every opening, judged from truth,
# against the same course without the feature's handover.
pcvpc_add_test(NAME experiments_gate_sequence_tests LABEL experiments
  SOURCES gate_sequence_test.cpp
  LIBS pcvpc_experiments
  TIMEOUT 300)
