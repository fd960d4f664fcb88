# Benchmark harness (registry, percentiles, JSON line) and the machine stall probe: measurement
# support for the runners and tools, linked by no flight node. pcvpc_bench runs the benchmarks the
# modules registered with pcvpc_add_bench_source(); this folder is configured after all of them.
add_library(pcvpc_bench_support src/bench.cpp src/stall_probe.cpp)
target_include_directories(pcvpc_bench_support PUBLIC include)
target_link_libraries(pcvpc_bench_support PUBLIC Threads::Threads)

get_property(BENCH_SOURCES GLOBAL PROPERTY PCVPC_BENCH_SOURCES)
get_property(BENCH_LIBS GLOBAL PROPERTY PCVPC_BENCH_LIBS)
add_executable(pcvpc_bench src/bench_main.cpp src/stall_bench.cpp ${BENCH_SOURCES})
target_link_libraries(pcvpc_bench PRIVATE pcvpc_bench_support ${BENCH_LIBS})
