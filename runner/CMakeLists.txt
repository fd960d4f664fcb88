# Lockstep runner, trials (one whole-stack flight, judged by the flight evaluator) and log I/O.
add_library(pcvpc_runner src/lockstep.cpp src/log_io.cpp src/trial.cpp)
target_include_directories(pcvpc_runner PUBLIC include)
target_link_libraries(pcvpc_runner PUBLIC pcvpc_evaluation pcvpc_tools pcvpc_sim pcvpc_perception
  pcvpc_estimator pcvpc_controller pcvpc_transport pcvpc_model pcvpc_params)
pcvpc_add_bench_source(bench/runner_bench.cpp)
pcvpc_add_bench_libs(pcvpc_runner)
