# Lockstep runner, trials (one whole-stack flight, judged by the flight evaluator), log I/O, and
# the log replay runner (one node's recorded inputs into a fresh node: pcvpc_replay, offline tuning).
add_library(pcvpc_runner src/lockstep.cpp src/fault_injection.cpp src/log_io.cpp src/trial.cpp
  src/replay.cpp src/control_compare.cpp src/stop_monitor.cpp src/stack_for.cpp)
target_include_directories(pcvpc_runner PUBLIC include)
target_link_libraries(pcvpc_runner PUBLIC pcvpc_evaluation pcvpc_bench_support pcvpc_sim pcvpc_perception
  pcvpc_estimator pcvpc_controller pcvpc_transport pcvpc_model pcvpc_params)
pcvpc_add_bench_source(bench/runner_bench.cpp)
pcvpc_add_bench_libs(pcvpc_runner)
