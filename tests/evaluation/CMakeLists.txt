# The flight evaluator (label `core`): image bounds against the pinhole camera, the verdict of each
# mission kind on hand-made message streams (independent of the flight stack), gate passages
# against geometry, the summary's JSON and verdict line.
pcvpc_add_test(NAME evaluation_tests LABEL core
  SOURCES evaluator_test.cpp gate_crossing_test.cpp verdict_test.cpp
  LIBS pcvpc_evaluation)
