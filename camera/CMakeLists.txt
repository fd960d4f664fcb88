# Camera: the vehicle's sensor driver (pcvpc_camera: frames from files, V4L2 or GStreamer through
# OpenCV, published as CAMERA) and the calibration-file reader (pcvpc_camera_calibration: ROS
# camera_info and OpenCV FileStorage), which other modules can use without video capture.
# videoio is found here, not at the top: only the driver captures video.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)

add_library(pcvpc_camera_calibration src/calibration.cpp)
target_include_directories(pcvpc_camera_calibration PUBLIC include)
target_include_directories(pcvpc_camera_calibration SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(pcvpc_camera_calibration
  PUBLIC pcvpc_model pcvpc_params Eigen3::Eigen
  PRIVATE opencv_core)

add_library(pcvpc_camera src/frame_source.cpp src/exposure.cpp src/camera_messages.cpp
  src/camera_node.cpp)
target_include_directories(pcvpc_camera PUBLIC include)
target_include_directories(pcvpc_camera SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(pcvpc_camera
  PUBLIC pcvpc_camera_calibration pcvpc_transport pcvpc_lcmtypes pcvpc_model pcvpc_params
         opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_videoio)

# The node binary is build/bin/pcvpc_camera (the target name is taken by the library).
add_executable(pcvpc_camera_main src/camera_main.cpp)
set_target_properties(pcvpc_camera_main PROPERTIES OUTPUT_NAME pcvpc_camera)
target_link_libraries(pcvpc_camera_main PRIVATE pcvpc_camera pcvpc_transport pcvpc_params)
