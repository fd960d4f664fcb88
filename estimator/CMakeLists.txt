# Velocity-attitude-feature estimator: library (logic, no LCM transport) + process + benchmark.
add_library(pcvpc_estimator
  src/estimator_params.cpp
  src/error_state_filter.cpp
  src/estimator.cpp
  src/estimator_messages.cpp
  src/estimator_node.cpp)
target_include_directories(pcvpc_estimator PUBLIC include)
target_link_libraries(pcvpc_estimator PUBLIC pcvpc_model pcvpc_params pcvpc_transport pcvpc_lcmtypes)

add_executable(pcvpc_estimator_main src/estimator_main.cpp)
set_target_properties(pcvpc_estimator_main PROPERTIES OUTPUT_NAME pcvpc_estimator)
target_link_libraries(pcvpc_estimator_main PRIVATE pcvpc_estimator pcvpc_transport pcvpc_params)

pcvpc_add_bench_source(bench/estimator_bench.cpp)
pcvpc_add_bench_libs(pcvpc_estimator)
