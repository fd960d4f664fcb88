pcvpc_add_test(NAME controller_ocp_test LABEL controller
  SOURCES ocp_derivatives_test.cpp
  LIBS pcvpc_controller)
pcvpc_add_test(NAME controller_solver_test LABEL controller
  SOURCES solver_test.cpp
  LIBS pcvpc_controller)
pcvpc_add_test(NAME controller_node_test LABEL controller
  SOURCES controller_node_test.cpp reference_generator_test.cpp estimate_acceptance_test.cpp
          mode_manager_test.cpp controller_failsafe_test.cpp mission_recovery_test.cpp
          penalty_solver_test.cpp formulation_test.cpp
  LIBS pcvpc_controller pcvpc_controller_model_loop pcvpc_params)
pcvpc_add_test(NAME controller_closed_loop_test LABEL controller
  SOURCES closed_loop_test.cpp
  LIBS pcvpc_controller pcvpc_controller_model_loop
  TIMEOUT 600)

# The IBVS baseline against ViSP's vpServo and geometry.
find_package(VISP REQUIRED)
pcvpc_add_test(NAME controller_ibvs_test LABEL controller
  SOURCES ibvs_test.cpp
  LIBS pcvpc_controller ${VISP_LIBRARIES})
target_include_directories(controller_ibvs_test PRIVATE ${VISP_INCLUDE_DIRS})
pcvpc_add_test(NAME controller_rate_loop_test LABEL controller
  SOURCES rate_loop_identification_test.cpp
  LIBS pcvpc_controller pcvpc_sim)
pcvpc_add_test(NAME controller_rti_test LABEL controller
  SOURCES rti_solver_test.cpp
  LIBS pcvpc_controller NLopt::nlopt)
# The controller's failsafe law, alone and flown on the simulator's plant.
pcvpc_add_test(NAME controller_velocity_hold_test LABEL controller
  SOURCES velocity_hold_test.cpp
  LIBS pcvpc_controller)
pcvpc_add_test(NAME controller_velocity_hold_flight_test LABEL controller
  SOURCES velocity_hold_flight_test.cpp
  LIBS pcvpc_controller pcvpc_controller_model_loop pcvpc_sim)
