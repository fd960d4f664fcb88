# Simulator tests (label sim): rendering geometry against AprilTag/OpenCV, dynamics invariants,
# actuator and rate-loop responses, sensors' noise statistics, determinism, scenarios (and the
# scenario as flown, written and loaded back; its vehicle: and node sections), commands.
pcvpc_add_test(NAME sim_renderer_tests LABEL sim SOURCES renderer_test.cpp
  LIBS pcvpc_sim pcvpc_params apriltag::apriltag ${OpenCV_LIBS} TIMEOUT 120)
pcvpc_add_test(NAME sim_tests LABEL sim
  SOURCES dynamics_test.cpp sensors_test.cpp scenario_command_test.cpp autopilot_test.cpp
    scenario_write_test.cpp scenario_vehicle_test.cpp
  LIBS pcvpc_sim pcvpc_params TIMEOUT 120)
