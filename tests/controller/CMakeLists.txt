pcvpc_add_test(NAME controller_ocp_test LABEL controller
  SOURCES ocp_derivatives_test.cpp
  LIBS pcvpc_controller)
pcvpc_add_test(NAME controller_solver_test LABEL controller
  SOURCES solver_test.cpp
  LIBS pcvpc_controller)
pcvpc_add_test(NAME controller_node_test LABEL controller
  SOURCES controller_node_test.cpp reference_generator_test.cpp
  LIBS pcvpc_controller pcvpc_controller_model_loop pcvpc_params)
pcvpc_add_test(NAME controller_closed_loop_test LABEL controller
  SOURCES closed_loop_test.cpp
  LIBS pcvpc_controller pcvpc_controller_model_loop
  TIMEOUT 600)
