# Benchmarks harness and command-line tools. Module folders add their bench sources with
# pcvpc_add_bench_source() and libraries with pcvpc_add_bench_libs(); tools/ is configured last.
add_library(pcvpc_tools src/bench.cpp src/stall_probe.cpp)
target_include_directories(pcvpc_tools PUBLIC include)
target_link_libraries(pcvpc_tools PUBLIC Threads::Threads)

get_property(BENCH_SOURCES GLOBAL PROPERTY PCVPC_BENCH_SOURCES)
get_property(BENCH_LIBS GLOBAL PROPERTY PCVPC_BENCH_LIBS)
add_executable(pcvpc_bench src/bench_main.cpp src/stall_bench.cpp ${BENCH_SOURCES})
target_link_libraries(pcvpc_bench PRIVATE pcvpc_tools ${BENCH_LIBS})

file(GLOB TOOL_CMAKE CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
foreach(f ${TOOL_CMAKE})
  get_filename_component(d ${f} DIRECTORY)
  add_subdirectory(${d})
endforeach()
