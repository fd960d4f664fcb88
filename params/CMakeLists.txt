add_library(pcvpc_params src/params.cpp)
target_include_directories(pcvpc_params PUBLIC include)
target_link_libraries(pcvpc_params PUBLIC yaml-cpp Eigen3::Eigen)
