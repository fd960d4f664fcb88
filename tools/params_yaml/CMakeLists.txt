# pcvpc_params_yaml: writes config/{sim,perception,estimator,controller}.yaml from the params
# structs' field declarations; the library is shared with the test that keeps config/ current.
add_library(pcvpc_config_yaml config_yaml.cpp)
target_include_directories(pcvpc_config_yaml PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pcvpc_config_yaml
  PUBLIC pcvpc_sim pcvpc_perception pcvpc_estimator pcvpc_controller pcvpc_params)

add_executable(pcvpc_params_yaml params_yaml_main.cpp)
target_link_libraries(pcvpc_params_yaml PRIVATE pcvpc_config_yaml)
