add_executable(params_probe params_probe.cpp)
set_target_properties(params_probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
target_link_libraries(params_probe PRIVATE pcvpc_params)

pcvpc_add_test(NAME params_tests LABEL core SOURCES params_test.cpp LIBS pcvpc_params)
add_dependencies(params_tests params_probe)

# Layers: a file loaded over a struct that holds values, optional keys, the keys a file sets.
pcvpc_add_test(NAME params_overlay_tests LABEL core SOURCES overlay_test.cpp LIBS pcvpc_params)

# Field declarations: validate, YAML writing, and the shipped config/ files kept current.
pcvpc_add_test(NAME params_fields_tests LABEL core SOURCES fields_test.cpp
  LIBS pcvpc_config_yaml)
