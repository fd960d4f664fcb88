# PCVPC controller: the OCP (single shooting, exact sensitivities), NLopt solvers, reference
# generation, the mode state machine (when a failsafe begins and who flies it), the velocity
# hold (the controller's failsafe law), the ControllerNode, and the IBVS baseline (ibvs/);
# pcvpc_controller is the LCM process.
add_library(pcvpc_controller
  src/controller_params.cpp
  src/ocp.cpp
  src/ocp_solver.cpp
  src/dense_qp.cpp
  src/rti_solver.cpp
  src/penalty_solver.cpp
  src/reference_generator.cpp
  src/mpc_controller.cpp
  src/command_output.cpp
  src/mode_manager.cpp
  src/velocity_hold.cpp
  src/controller_node.cpp
  src/estimate_acceptance.cpp
  src/mission_store.cpp
  src/ibvs/ibvs_law.cpp
  src/ibvs/ibvs_controller_node.cpp)
target_include_directories(pcvpc_controller PUBLIC include)
target_link_libraries(pcvpc_controller PUBLIC pcvpc_model pcvpc_params pcvpc_transport pcvpc_lcmtypes
  Eigen3::Eigen PRIVATE NLopt::nlopt)

add_executable(pcvpc_controller_main src/controller_main.cpp)
set_target_properties(pcvpc_controller_main PROPERTIES OUTPUT_NAME pcvpc_controller)
target_link_libraries(pcvpc_controller_main PRIVATE pcvpc_controller pcvpc_transport pcvpc_params)

# Closed-loop flight on the prediction model (header-only harness shared with the tests).
add_library(pcvpc_controller_model_loop INTERFACE)
target_include_directories(pcvpc_controller_model_loop INTERFACE bench)
target_link_libraries(pcvpc_controller_model_loop INTERFACE pcvpc_controller)

pcvpc_add_bench_source(bench/solver_bench.cpp)
pcvpc_add_bench_libs(pcvpc_controller pcvpc_controller_model_loop)
