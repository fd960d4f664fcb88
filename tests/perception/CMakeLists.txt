# Perception: params, PnP, corner refinement, the detection logic and its edge cases, the node,
# and accuracy on frames rendered by the simulator's renderer (label `perception`).
pcvpc_add_test(NAME perception_tests LABEL perception
  SOURCES perception_params_test.cpp tag_pose_test.cpp corner_refinement_test.cpp
          tag_perception_test.cpp perception_node_test.cpp perception_messages_test.cpp
          bundle_pose_test.cpp
  LIBS pcvpc_perception pcvpc_perception_synth apriltag::apriltag ${OpenCV_LIBS}
  TIMEOUT 120)
target_include_directories(perception_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
add_dependencies(perception_tests pcvpc_perception_main)

pcvpc_add_test(NAME perception_accuracy_tests LABEL perception
  SOURCES perception_accuracy_test.cpp multi_tag_test.cpp bundle_accuracy_test.cpp
  LIBS pcvpc_perception pcvpc_perception_synth pcvpc_sim
  TIMEOUT 300)

# Perception through the lens models CAMERA carries: renders through a barrel and a fisheye lens,
# a fisheye read as plumb-bob, and ViSP's AprilTag image (visp-images-data) distorted through
# each lens and passed through the camera node.
pcvpc_add_test(NAME lens_perception_tests LABEL perception
  SOURCES lens_perception_test.cpp
  LIBS pcvpc_perception pcvpc_perception_synth pcvpc_sim pcvpc_camera pcvpc_camera_calibration
       opencv_calib3d opencv_imgcodecs opencv_imgproc
  TIMEOUT 300)
target_include_directories(lens_perception_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
