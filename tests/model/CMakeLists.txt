# Core geometry and model tests (label `core`): quaternion/bearing identities, camera against
# OpenCV, the PCVPC model against rigid-body geometry, analytic Jacobians and RK4 sensitivities
# against finite differences, and the interaction matrix against ViSP.
find_package(VISP REQUIRED)

pcvpc_add_test(NAME model_tests LABEL core
  SOURCES
    quaternion_bearing_test.cpp
    camera_test.cpp
    lens_model_test.cpp
    model_jacobian_test.cpp
    model_geometry_test.cpp
    interaction_test.cpp
    trajectory_test.cpp
  LIBS pcvpc_model pcvpc_params ${OpenCV_LIBS} ${VISP_LIBRARIES}
  TIMEOUT 120)
target_include_directories(model_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS}
                           ${VISP_INCLUDE_DIRS})
