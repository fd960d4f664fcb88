pcvpc_add_test(NAME bench_tests LABEL core SOURCES stall_probe_test.cpp LIBS pcvpc_bench_support)
add_dependencies(bench_tests pcvpc_stallprobe)
