# How a flight is judged and shown: the flight evaluator (reads SIM_TRUTH: evaluation only), the
# verdict of each mission kind and its one-line text, gate passages, report helpers and gnuplot
# plots. Below the runner: the lockstep trial (runner/), the experiments and the flight tools judge
# every flight with it.
add_library(pcvpc_evaluation src/evaluator.cpp src/gate_crossing.cpp src/gate_course.cpp
  src/verdict.cpp src/report.cpp src/plots.cpp)
target_include_directories(pcvpc_evaluation PUBLIC include)
target_link_libraries(pcvpc_evaluation PUBLIC pcvpc_bench_support pcvpc_sim pcvpc_controller pcvpc_transport
  pcvpc_model)
