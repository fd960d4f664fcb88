# Perception node (pcvpc_perception): AprilTag 3 detection + square-tag PnP (perception/include/pcvpc/perception/perception_params.hpp).
# Written by pcvpc_params_yaml from the struct's visit(), which declares every key once
# with its range: change the struct, then run `build/bin/pcvpc_params_yaml --write config`.
# Every key is optional (the value shown is the built-in default); unknown keys are rejected.
# Keys equal the field names; units are in the names and the comments.

family: tag36h11  # AprilTag family; one of tag36h11 | tag36h10 | tag25h9 | tag16h5
# tag ids perception measures (TAG tags[]); others are rejected as wrong_id [-]
accepted_ids: [0]  # integers in [0, 1000000], 1..1000 elements
tag_size_m: 1.0  # black-border edge length of the tag (AprilTag "tagsize") [m]; in [0.001, 100]
# black-border edge of each accepted id, in the order of accepted_ids; empty: tag_size_m for every
# id [m]
tag_sizes_m: []  # each in [0.001, 100], 0..1000 elements
# the tag whose bearing, distance and pose fill TAG's top-level fields (the estimator's feature);
# every other accepted tag is listed in TAG's tags[] only; -1: the first of accepted_ids [-]
target_id: -1  # integer in [-1, 1000000]
# quad detection on an image decimated by this factor; 2: 100 % detection down to 24 px tags at ~1
# ms, 3 loses small tags [-]
quad_decimate: 2.0  # in [1, 8]
quad_sigma: 0.0  # Gaussian blur of the segmentation image, 0 = off [px]; in [0, 10]
nthreads: 1  # detector worker threads [-]; integer in [1, 64]
refine_edges: true  # snap quad edges to full-resolution gradients
decode_sharpening: 0.25  # sharpening of the sampled payload [-]; in [0, 10]
quad_min_cluster_pixels: 5  # smallest connected component considered [px]; integer in [0, 100000]
# tiles with less local contrast are ignored: skips noise texture (8 DN noise: p50 15 ms at 5, 6 ms
# at 40, 1.3 ms at 50); tags need more black/white contrast than this (sim: 220 DN) [grey levels]
quad_min_white_black_diff: 50  # integer in [0, 255]
quad_max_line_fit_mse: 10.0  # quad edge line-fit MSE limit [px²]; in [0, 1000]
min_decision_margin: 20.0  # reject decodes with a lower AprilTag decision margin [-]; in [0, 1000]
# corrected bits allowed (also the detector's bits_corrected; 3 would build a quick-decode table of
# hundreds of MB) [-]
max_hamming: 1  # integer in [0, 2]
max_reprojection_error_px: 2.0  # RMS corner reprojection error limit [px]; in [0.001, 1000]
# re-measure the border edges and fit them as straight lines in undistorted coordinates
# (corner_refinement.hpp); distorted: only for frames with non-zero distortion
refine_corners: always  # one of off | distorted | always
# frames with distortion: when the frame itself yields no accepted tag, detect again on the frame
# undistorted to a pinhole camera with the same K (strongly bent borders defeat AprilTag's
# straight-line quads), then map the corners back and refine them in the frame
rectify_fallback: true
# ippe: OpenCV solvePnP(SOLVEPNP_IPPE_SQUARE) on undistorted normalised corners; apriltag:
# AprilTag's estimate_tag_pose (homography + orthogonal iteration) on the same
pose_method: ippe  # one of ippe | apriltag
# ippe only: refine the IPPE pose by Levenberg–Marquardt on the reprojection error
pose_refine_lm: true
# tags that form one landmark L (each one of accepted_ids, the target among them): TAG's top level
# becomes L's pose from one PnP over the corners of every detected bundle tag; empty: off, the top
# level is the target tag [-]
bundle_ids: []  # integers in [0, 1000000], 0..64 elements
# pose of each bundle tag in L, 7 numbers per entry of bundle_ids in its order: centre p_l (x, y, z)
# [m], then q_lt (w, x, y, z) T -> L, unit norm [-]
bundle_poses_l: []  # each in [-100, 100], 0..448 elements
# weight of a bundle tag's corners in the joint PnP, from its mean border edge L [px] and its
# viewing angle θ (normal vs line of sight, from its own PnP): edge_cos4 = L cos⁴θ (measured
# corner error ~ 1/cos²θ, and variance ~ 1/L for line fits over L px), edge_length = L, uniform =
# 1
bundle_weighting: edge_cos4  # one of edge_cos4 | edge_length | uniform
# bundle tags seen at a larger viewing angle θ are left out of the joint PnP while one within it is
# measured (measured corner error at 60-70°: 7× that below 30°); 90: never [deg]
bundle_max_obliquity_deg: 60.0  # in [0, 90]
