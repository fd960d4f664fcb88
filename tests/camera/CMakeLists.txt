# Camera: calibration files (ROS camera_info, OpenCV FileStorage) against OpenCV's own projection,
# the frame sources and stamps, the node in process, and the node binary over udpm inside a
# private network namespace (needs root, as CI is; fails, never skips, without it).
pcvpc_add_test(NAME camera_tests LABEL camera
  SOURCES calibration_test.cpp frame_source_test.cpp camera_node_test.cpp
  LIBS pcvpc_camera pcvpc_camera_calibration opencv_calib3d opencv_imgcodecs opencv_videoio
       opencv_imgproc
  TIMEOUT 120)
pcvpc_add_test(NAME camera_lcm_tests LABEL camera SOURCES camera_lcm_test.cpp
  LIBS pcvpc_camera opencv_imgcodecs opencv_videoio opencv_imgproc PkgConfig::LCM
  TIMEOUT 180)
add_dependencies(camera_lcm_tests pcvpc_camera_main)
