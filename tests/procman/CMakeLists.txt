# procman: config parser, exec-line splitting, process manager, script runner and the launcher
# binary. Every test is fast (sub-second to ~2 s) and asserts on states, never on wall time.
pcvpc_add_test(NAME procman_tests LABEL integration
  SOURCES parser_test.cpp exec_line_test.cpp process_manager_test.cpp script_runner_test.cpp
          launcher_test.cpp
  LIBS pcvpc_procman
  TIMEOUT 60)
add_dependencies(procman_tests pcvpc_procman_bin)
