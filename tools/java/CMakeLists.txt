# Java tools on Debian's lcm.jar: the log checker (decodes a flight log with
# build/lcmtypes/pcvpc_lcmtypes.jar, what lcm-spy uses), the lcm-spy launcher of ./pcvpc spy
# (PcvpcSpy: the URL's recv_buf_size applied, PcvpcLcmUrl) and the frame counter its test uses.
set(JAVA_OUT ${CMAKE_CURRENT_BINARY_DIR}/classes)
set(JAVA_SOURCES PcvpcLogCheck.java PcvpcLcmUrl.java PcvpcSpy.java PcvpcFrameCount.java)
set(JAVA_CLASSES)
foreach(src ${JAVA_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  list(APPEND JAVA_CLASSES ${JAVA_OUT}/${name}.class)
endforeach()
list(TRANSFORM JAVA_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
add_custom_command(
  OUTPUT ${JAVA_CLASSES}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${JAVA_OUT}
  COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -cp /usr/share/java/lcm.jar -d ${JAVA_OUT} ${JAVA_SOURCES}
  DEPENDS ${JAVA_SOURCES}
  COMMENT "javac PcvpcLogCheck PcvpcLcmUrl PcvpcSpy PcvpcFrameCount")
add_custom_target(pcvpc_logcheck_java ALL DEPENDS ${JAVA_CLASSES})
