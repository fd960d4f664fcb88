# Message hygiene (checked decode, finiteness, counters), the injected publisher interface, channel
# names, and the LCM binding used by the thin *_main.cpp process runners.
add_library(pcvpc_transport src/hygiene.cpp src/wire.cpp src/lcm_binding.cpp src/node_clock.cpp src/flight.cpp
  src/input_clock.cpp)
target_include_directories(pcvpc_transport PUBLIC include)
target_link_libraries(pcvpc_transport PUBLIC pcvpc_lcmtypes PkgConfig::LCM)
pcvpc_add_bench_source(bench/flight_bench.cpp)
pcvpc_add_bench_libs(pcvpc_transport)
