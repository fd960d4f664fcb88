# Fuzzing (label `fuzz`): one libFuzzer target per LCM message type and one for the MAVLink
# parser, under AddressSanitizer + UndefinedBehaviorSanitizer, built with clang-14 in build/fuzz
# (targets/CMakeLists.txt) and run for a fixed number of executions from seeds written by
# make_seeds and mavlink_make_seeds. fuzz.build configures, builds and seeds; every fuzz.<type>
# needs it.
find_program(PCVPC_CLANGXX clang++-14 REQUIRED)
set(FUZZ_BUILD ${CMAKE_BINARY_DIR}/fuzz)
set(PCVPC_FUZZ_RUNS 1000000 CACHE STRING "executions per fuzz target in ctest")
add_test(NAME fuzz.build
  COMMAND sh -c "'${CMAKE_COMMAND}' -S '${CMAKE_CURRENT_SOURCE_DIR}/targets' -B '${FUZZ_BUILD}' \
-DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER='${PCVPC_CLANGXX}' \
-DPCVPC_SOURCE_DIR='${PROJECT_SOURCE_DIR}' -DPCVPC_LCMTYPES_DIR='${CMAKE_BINARY_DIR}/lcmtypes/cpp' >/dev/null \
&& '${CMAKE_COMMAND}' --build '${FUZZ_BUILD}' -j2 \
&& rm -rf '${FUZZ_BUILD}/seeds' && '${FUZZ_BUILD}/make_seeds' '${FUZZ_BUILD}/seeds' \
&& '${FUZZ_BUILD}/mavlink_make_seeds' '${FUZZ_BUILD}/seeds/mavlink_frames'")
set_tests_properties(fuzz.build PROPERTIES FIXTURES_SETUP fuzz_targets LABELS fuzz TIMEOUT 300)
foreach(type imu_t velocity_t heading_t image_t tag_detection_t state_estimate_t control_cmd_t
        mpc_plan_t reference_t truth_t sim_status_t node_health_t autopilot_status_t)
  add_test(NAME fuzz.${type}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_target.sh ${FUZZ_BUILD} ${type} ${PCVPC_FUZZ_RUNS})
  set_tests_properties(fuzz.${type} PROPERTIES FIXTURES_REQUIRED fuzz_targets LABELS fuzz
                       TIMEOUT 300)
endforeach()
# The MAVLink parser (mavlink/fuzz/parser_fuzz.cpp): bytes as a stream and as a datagram, every
# frame decoded and written again; it scans every byte, so an execution costs more than a
# rejected LCM payload (~5000 exec/s, 1e6 executions ≈ 200 s on 2 cores).
add_test(NAME fuzz.mavlink_frames
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_target.sh ${FUZZ_BUILD} mavlink_frames ${PCVPC_FUZZ_RUNS})
set_tests_properties(fuzz.mavlink_frames PROPERTIES FIXTURES_REQUIRED fuzz_targets LABELS fuzz
                     TIMEOUT 600)
