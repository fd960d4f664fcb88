# Lockstep runner, flight evaluation (reads truth: evaluation only) and plots.
add_library(pcvpc_runner src/lockstep.cpp src/evaluator.cpp src/plots.cpp src/log_io.cpp src/trial.cpp src/experiment.cpp src/report.cpp
  src/visual_prediction.cpp src/ibvs_baseline.cpp src/latency.cpp)
# Log replay runner: one node's recorded inputs into a fresh node (pcvpc_replay, offline tuning).
target_sources(pcvpc_runner PRIVATE src/replay.cpp)
target_include_directories(pcvpc_runner PUBLIC include)
target_link_libraries(pcvpc_runner PUBLIC pcvpc_bench_support pcvpc_sim pcvpc_perception pcvpc_estimator pcvpc_controller
  pcvpc_transport pcvpc_model pcvpc_params)
target_include_directories(pcvpc_runner PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(pcvpc_runner PRIVATE ${OpenCV_LIBS})
pcvpc_add_bench_source(bench/runner_bench.cpp)
pcvpc_add_bench_libs(pcvpc_runner)
