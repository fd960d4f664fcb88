# Estimator tests (label estimator). The truth comes from an in-process flat-trajectory generator
# (synthetic_flight.*), independent of the simulator.
add_library(pcvpc_estimator_testsupport STATIC synthetic_flight.cpp)
target_include_directories(pcvpc_estimator_testsupport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pcvpc_estimator_testsupport PUBLIC pcvpc_model pcvpc_lcmtypes)

pcvpc_add_test(NAME estimator_tests LABEL estimator TIMEOUT 120
  SOURCES synthetic_flight_test.cpp error_state_filter_test.cpp estimator_test.cpp
          estimator_accuracy_test.cpp estimator_node_test.cpp estimator_messages_test.cpp
          orientation_feature_test.cpp target_sequence_test.cpp
  LIBS pcvpc_estimator pcvpc_estimator_testsupport pcvpc_perception)
add_dependencies(estimator_tests pcvpc_estimator_main)
