pcvpc_add_test(NAME tools_tests LABEL core SOURCES stall_probe_test.cpp LIBS pcvpc_tools)
add_dependencies(tools_tests pcvpc_stallprobe)
