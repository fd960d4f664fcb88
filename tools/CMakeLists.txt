# Command-line tools: one folder per group, each main a thin layer over a library. No library links
# anything here.
file(GLOB TOOL_CMAKE CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
foreach(f ${TOOL_CMAKE})
  get_filename_component(d ${f} DIRECTORY)
  add_subdirectory(${d})
endforeach()
