# Perception node (pcvpc_perception): AprilTag 3 detection + square-tag PnP on CAMERA frames.
# Keys equal the fields of pcvpc::perception::PerceptionParams; every key is optional (the
# in-class defaults below were chosen by measurement: `pcvpc_bench perception --sweep`).

# Tag
family: tag36h11          # tag36h11 | tag36h10 | tag25h9 | tag16h5
accepted_ids: [0]         # ids that count as the landmark
tag_size_m: 1.0           # black-border edge [m] (AprilTag "tagsize")

# AprilTag detector
quad_decimate: 2.0        # 2: 100 % detection down to 24 px tags at ~1 ms; 3 loses small tags
quad_sigma: 0.0           # segmentation blur [px]
nthreads: 1
refine_edges: true
decode_sharpening: 0.25
quad_min_cluster_pixels: 5
quad_min_white_black_diff: 50   # [DN] skips noise texture (8 DN noise: p50 15 ms at 5, 6 ms at 40, 1.3 ms at 50);
                                # tags need more black/white contrast than this (sim: 220 DN)
quad_max_line_fit_mse: 10.0     # [px^2]

# Acceptance
min_decision_margin: 20.0
max_hamming: 1                  # 0..2 (also the detector's bits_corrected)
max_reprojection_error_px: 2.0  # RMS corner reprojection error [px]

# Corners and pose
refine_corners: always    # off | distorted | always: straight-edge refit in undistorted coordinates
rectify_fallback: true    # distorted frames: retry on the undistorted image when nothing is found
pose_method: ippe         # ippe (OpenCV IPPE_SQUARE) | apriltag (estimate_tag_pose)
pose_refine_lm: true      # ippe: Levenberg-Marquardt polish of the reprojection error
