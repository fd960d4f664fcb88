# Perception: AprilTag 3 detection + square-tag PnP on CAMERA frames, publishing TAG.
add_library(pcvpc_perception
  src/perception_params.cpp
  src/tag_pose.cpp
  src/bundle_pose.cpp
  src/corner_refinement.cpp
  src/tag_perception.cpp
  src/perception_messages.cpp
  src/perception_node.cpp)
target_include_directories(pcvpc_perception PUBLIC include)
target_include_directories(pcvpc_perception SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(pcvpc_perception
  PUBLIC pcvpc_lcmtypes pcvpc_transport pcvpc_model pcvpc_params
  PRIVATE apriltag::apriltag ${OpenCV_LIBS})

# The node binary is build/bin/pcvpc_perception (the target name is taken by the library).
add_executable(pcvpc_perception_main src/perception_main.cpp)
set_target_properties(pcvpc_perception_main PROPERTIES OUTPUT_NAME pcvpc_perception)
target_link_libraries(pcvpc_perception_main PRIVATE pcvpc_perception pcvpc_transport pcvpc_params)

# Test/benchmark support (not flight code): an independent ray-casting tag renderer.
add_library(pcvpc_perception_synth testing/src/synthetic_tag.cpp)
target_include_directories(pcvpc_perception_synth PUBLIC testing/include)
target_include_directories(pcvpc_perception_synth SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(pcvpc_perception_synth
  PUBLIC pcvpc_lcmtypes pcvpc_model
  PRIVATE apriltag::apriltag apriltag::apriltag-utils ${OpenCV_LIBS})

# `pcvpc_bench perception`: detection + PnP on frames rendered by the simulator.
if(TARGET pcvpc_sim)
  pcvpc_add_bench_source(bench/perception_bench.cpp)
  pcvpc_add_bench_source(bench/bundle_bench.cpp)
  pcvpc_add_bench_libs(pcvpc_perception pcvpc_perception_synth pcvpc_sim)
endif()
