# Java log checker: decodes a flight log with build/lcmtypes/pcvpc_lcmtypes.jar (what lcm-spy uses).
set(JAVA_OUT ${CMAKE_CURRENT_BINARY_DIR}/classes)
add_custom_command(
  OUTPUT ${JAVA_OUT}/PcvpcLogCheck.class
  COMMAND ${CMAKE_COMMAND} -E make_directory ${JAVA_OUT}
  COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -cp /usr/share/java/lcm.jar -d ${JAVA_OUT}
          ${CMAKE_CURRENT_SOURCE_DIR}/PcvpcLogCheck.java
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/PcvpcLogCheck.java
  COMMENT "javac PcvpcLogCheck")
add_custom_target(pcvpc_logcheck_java ALL DEPENDS ${JAVA_OUT}/PcvpcLogCheck.class)
