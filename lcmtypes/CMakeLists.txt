# Generates C++ headers (target pcvpc_lcmtypes) and the Java jar for lcm-spy from lcmtypes/*.lcm.
file(GLOB LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)

set(CPP_OUT ${CMAKE_CURRENT_BINARY_DIR}/cpp)
set(JAVA_OUT ${CMAKE_CURRENT_BINARY_DIR}/java)
set(CLASS_OUT ${CMAKE_CURRENT_BINARY_DIR}/classes)
set(JAR ${CMAKE_CURRENT_BINARY_DIR}/pcvpc_lcmtypes.jar)

set(HPP_FILES)
set(JAVA_FILES)
foreach(lcm ${LCM_FILES})
  get_filename_component(base ${lcm} NAME_WE)        # pcvpc_imu_t
  string(REGEX REPLACE "^pcvpc_" "" type ${base})    # imu_t
  list(APPEND HPP_FILES ${CPP_OUT}/pcvpc/${type}.hpp)
  list(APPEND JAVA_FILES ${JAVA_OUT}/pcvpc/${type}.java)
endforeach()

add_custom_command(
  OUTPUT ${HPP_FILES}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CPP_OUT}
  COMMAND ${LCM_GEN} --cpp --cpp-hpath ${CPP_OUT} ${LCM_FILES}
  DEPENDS ${LCM_FILES}
  COMMENT "lcm-gen --cpp")

set(LCM_JAR /usr/share/java/lcm.jar)
add_custom_command(
  OUTPUT ${JAR}
  COMMAND ${CMAKE_COMMAND} -E remove_directory ${JAVA_OUT}
  COMMAND ${CMAKE_COMMAND} -E remove_directory ${CLASS_OUT}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${JAVA_OUT}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CLASS_OUT}
  COMMAND ${LCM_GEN} --java --jpath ${JAVA_OUT} ${LCM_FILES}
  COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -cp ${LCM_JAR} -d ${CLASS_OUT} ${JAVA_FILES}
  COMMAND ${Java_JAR_EXECUTABLE} cf ${JAR} -C ${CLASS_OUT} .
  DEPENDS ${LCM_FILES}
  COMMENT "lcm-gen --java + javac + jar -> pcvpc_lcmtypes.jar")

add_custom_target(pcvpc_lcmtypes_gen ALL DEPENDS ${HPP_FILES} ${JAR})

add_library(pcvpc_lcmtypes INTERFACE)
add_dependencies(pcvpc_lcmtypes pcvpc_lcmtypes_gen)
# SYSTEM: lcm-gen's hash code for nested types compares a function pointer with void* (-Wpedantic).
target_include_directories(pcvpc_lcmtypes SYSTEM INTERFACE ${CPP_OUT})
target_link_libraries(pcvpc_lcmtypes INTERFACE PkgConfig::LCM)
# lcm-gen 1.3.1's decoders write a double array through an int64_t pointer
# (lcm_coretypes.h: __double_decode_array), which C++'s aliasing rules do not allow: at -O2 and
# -O3, `imu_t m{}; m.decode(...)` leaves m.gyro and m.accel zero (LcmTypes.LcmGenDecodesDoubleArrays
# fails without this flag). Everything that includes the generated headers is built without the
# type-based aliasing assumption, as the Linux kernel is.
target_compile_options(pcvpc_lcmtypes INTERFACE -fno-strict-aliasing)
