# The fuzz targets, a project of their own: libFuzzer needs clang (the main build uses g++), and
# the targets link only the lcmtypes (header-only, lcm-gen output of the main build) and the
# transport's validation code, not AprilTag, OpenCV or the solver.
#   cmake -S tests/fuzz/targets -B build/fuzz -DCMAKE_CXX_COMPILER=clang++-14 \
#         -DPCVPC_SOURCE_DIR=<repo> -DPCVPC_LCMTYPES_DIR=<main build>/lcmtypes/cpp
cmake_minimum_required(VERSION 3.16)
project(pcvpc_fuzz CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer); got ${CMAKE_CXX_COMPILER_ID}")
endif()
if(NOT PCVPC_SOURCE_DIR OR NOT PCVPC_LCMTYPES_DIR)
  message(FATAL_ERROR "set PCVPC_SOURCE_DIR and PCVPC_LCMTYPES_DIR")
endif()

set(SAN -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
set(INCLUDES ${PCVPC_SOURCE_DIR}/transport/include ${PCVPC_LCMTYPES_DIR}
    ${CMAKE_CURRENT_SOURCE_DIR})

# The code under test, instrumented for coverage and the sanitizers.
add_library(pcvpc_wire_fuzz STATIC ${PCVPC_SOURCE_DIR}/transport/src/hygiene.cpp
                                   ${PCVPC_SOURCE_DIR}/transport/src/wire.cpp)
target_include_directories(pcvpc_wire_fuzz PUBLIC ${INCLUDES})
target_compile_options(pcvpc_wire_fuzz PUBLIC -O1 -g ${SAN} -fsanitize=fuzzer-no-link)
target_link_options(pcvpc_wire_fuzz PUBLIC ${SAN})

set(PCVPC_FUZZ_TYPES imu_t velocity_t heading_t image_t tag_detection_t state_estimate_t
    control_cmd_t mpc_plan_t reference_t truth_t sim_status_t node_health_t autopilot_status_t)
foreach(type ${PCVPC_FUZZ_TYPES})
  add_executable(fuzz_${type} decode_fuzz.cpp)
  target_compile_definitions(fuzz_${type} PRIVATE PCVPC_FUZZ_MSG=${type})
  target_compile_options(fuzz_${type} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${type} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${type} PRIVATE pcvpc_wire_fuzz)
endforeach()

add_executable(make_seeds make_seeds.cpp)
target_include_directories(make_seeds PRIVATE ${INCLUDES} ${PCVPC_SOURCE_DIR}/tests/transport)

# The MAVLink parser (mavlink/): the codec's sources, instrumented, under the same sanitizers; its
# seeds (frames of every message, garbage, a signed and an unknown frame) from mavlink_make_seeds.
set(MAVLINK_CODEC ${PCVPC_SOURCE_DIR}/mavlink/src/message_def.cpp
    ${PCVPC_SOURCE_DIR}/mavlink/src/codec.cpp ${PCVPC_SOURCE_DIR}/mavlink/src/parser.cpp)
add_library(pcvpc_mavlink_fuzz STATIC ${MAVLINK_CODEC})
target_include_directories(pcvpc_mavlink_fuzz PUBLIC ${PCVPC_SOURCE_DIR}/mavlink/include)
target_compile_options(pcvpc_mavlink_fuzz PUBLIC -O1 -g ${SAN} -fsanitize=fuzzer-no-link)
target_link_options(pcvpc_mavlink_fuzz PUBLIC ${SAN})
add_executable(fuzz_mavlink_frames ${PCVPC_SOURCE_DIR}/mavlink/fuzz/parser_fuzz.cpp)
target_compile_options(fuzz_mavlink_frames PRIVATE -fsanitize=fuzzer)
target_link_options(fuzz_mavlink_frames PRIVATE -fsanitize=fuzzer)
target_link_libraries(fuzz_mavlink_frames PRIVATE pcvpc_mavlink_fuzz)
add_executable(mavlink_make_seeds ${PCVPC_SOURCE_DIR}/mavlink/fuzz/make_seeds.cpp ${MAVLINK_CODEC})
target_include_directories(mavlink_make_seeds PRIVATE ${PCVPC_SOURCE_DIR}/mavlink/include)
