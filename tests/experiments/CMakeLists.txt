# Experiments (label `experiments`): the IBVS baseline against ViSP's vpServo and geometry, the
# visual-prediction study against point kinematics, and every experiment of pcvpc_experiment in a
# reduced form (outputs parse; a failing flight is reported as failed).
find_package(VISP REQUIRED)

pcvpc_add_test(NAME experiments_unit_tests LABEL experiments
  SOURCES ibvs_test.cpp visual_prediction_test.cpp
  LIBS pcvpc_runner ${VISP_LIBRARIES}
  TIMEOUT 120)
target_include_directories(experiments_unit_tests PRIVATE ${VISP_INCLUDE_DIRS})

pcvpc_add_test(NAME experiments_cli_tests LABEL experiments
  SOURCES experiments_cli_test.cpp
  LIBS pcvpc_params
  TIMEOUT 300)
add_dependencies(experiments_cli_tests pcvpc_experiment)
