add_executable(lcm_peer lcm_peer.cpp)
set_target_properties(lcm_peer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
target_link_libraries(lcm_peer PRIVATE pcvpc_transport)

pcvpc_add_test(NAME transport_tests LABEL core
  SOURCES roundtrip_test.cpp hygiene_test.cpp wire_test.cpp jar_test.cpp realtime_test.cpp
          node_clock_test.cpp input_clock_test.cpp flight_test.cpp
  LIBS pcvpc_transport)
pcvpc_add_test(NAME transport_udpm_tests LABEL core SOURCES udpm_test.cpp LIBS pcvpc_transport)
add_dependencies(transport_udpm_tests lcm_peer)
