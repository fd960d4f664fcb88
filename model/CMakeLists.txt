# Geometry, camera and the PCVPC model: the shared mathematical core of every node.
file(GLOB MODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(pcvpc_model ${MODEL_SOURCES})
target_include_directories(pcvpc_model PUBLIC include)
target_link_libraries(pcvpc_model PUBLIC Eigen3::Eigen pcvpc_params)

# Microbenchmark `pcvpc_bench model` (f, jacobians, stepWithSensitivities).
pcvpc_add_bench_source(bench/model_bench.cpp)
pcvpc_add_bench_libs(pcvpc_model)
