# The paper's experiments and what judges and shows a flight.
#
# pcvpc_evaluation: the flight evaluator (reads SIM_TRUTH: evaluation only), report helpers and
# gnuplot plots. It depends on no runner, so the lockstep trial (runner/) and the flight tools can
# judge flights with it.
add_library(pcvpc_evaluation src/evaluator.cpp src/gate_crossing.cpp src/report.cpp src/plots.cpp)
target_include_directories(pcvpc_evaluation PUBLIC include)
target_link_libraries(pcvpc_evaluation PUBLIC pcvpc_bench_support pcvpc_sim pcvpc_controller pcvpc_transport
  pcvpc_model)

# pcvpc_experiments: one file per experiment (trials, summary, figures), the registry behind
# pcvpc_experiment, campaigns and their shards, the parallel trial pool and the latency analysis
# of real-time flight logs.
add_library(pcvpc_experiments
  src/experiment.cpp
  src/campaign.cpp
  src/shards.cpp
  src/trial_record.cpp
  src/parallel_trials.cpp
  src/outputs.cpp
  src/gate_reach.cpp
  src/gate_any_pose.cpp
  src/quarter_circle.cpp
  src/success_rate.cpp
  src/circle_fixed_heading.cpp
  src/visual_prediction.cpp
  src/ibvs_baseline.cpp
  src/faults.cpp
  src/fastest_points.cpp
  src/fastest_arc.cpp
  src/gate_sequence.cpp
  src/orbit.cpp
  src/course_bound.cpp
  src/latency.cpp)
target_include_directories(pcvpc_experiments PUBLIC include)
target_link_libraries(pcvpc_experiments PUBLIC pcvpc_evaluation pcvpc_runner pcvpc_bench_support pcvpc_sim
  pcvpc_controller pcvpc_transport pcvpc_model pcvpc_params)
target_include_directories(pcvpc_experiments PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(pcvpc_experiments PRIVATE NLopt::nlopt)  # the point-mass course bound
target_link_libraries(pcvpc_experiments PRIVATE ${OpenCV_LIBS})

pcvpc_add_bench_source(bench/latency_bench.cpp)
pcvpc_add_bench_libs(pcvpc_experiments)
