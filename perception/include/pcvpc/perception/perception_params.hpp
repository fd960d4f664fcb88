#pragma once
/// @file
/// Parameters of the tag perception (AprilTag 3 detector, tag selection, pose checks).
/// YAML keys equal field names (config/perception.yaml).

#include <string>
#include <vector>

namespace pcvpc::params {
class ParamReader;
}

namespace pcvpc::perception {

/// Tag detection and PnP settings. Defaults were chosen by measurement (see README / bench).
struct PerceptionParams {
  // --- Tag ---------------------------------------------------------------------------------
  std::string family = "tag36h11";   ///< AprilTag family: tag36h11, tag36h10, tag25h9, tag16h5
  std::vector<int> accepted_ids{0};  ///< tag ids that count as the landmark [-]
  double tag_size_m = 1.0;  ///< black-border edge length of the tag [m] (AprilTag "tagsize")

  // --- AprilTag 3 detector (apriltag_detector_t fields of the same name) ---------------------
  double quad_decimate = 2.0;          ///< quad detection on an image decimated by this factor [-]
  double quad_sigma = 0.0;             ///< Gaussian blur of the segmentation image [px], 0 = off
  int nthreads = 1;                    ///< detector worker threads [-]
  bool refine_edges = true;            ///< snap quad edges to full-resolution gradients
  double decode_sharpening = 0.25;     ///< sharpening of the sampled payload [-]
  int quad_min_cluster_pixels = 5;     ///< smallest connected component considered [px]
  int quad_min_white_black_diff = 50;  ///< tiles with less local contrast are ignored [grey levels]
  double quad_max_line_fit_mse = 10.0;  ///< quad edge line-fit MSE limit [px²]

  // --- Acceptance checks ---------------------------------------------------------------------
  double min_decision_margin = 20.0;  ///< reject decodes with a lower AprilTag decision margin [-]
  int max_hamming = 1;  ///< corrected bits allowed (also the detector's bits_corrected) [-], 0..2
  double max_reprojection_error_px = 2.0;  ///< RMS corner reprojection error limit [px]

  // --- Corners ------------------------------------------------------------------------------
  /// Re-measure the border edges and fit them as straight lines in undistorted coordinates
  /// (corner_refinement.hpp): "off", "distorted" (only for frames with non-zero distortion),
  /// "always".
  std::string refine_corners = "always";
  /// For frames with distortion: when the frame itself yields no accepted tag, detect again on
  /// the frame undistorted to a pinhole camera with the same K (strongly bent borders defeat
  /// AprilTag's straight-line quads), then map the corners back and refine them in the frame.
  bool rectify_fallback = true;

  // --- Pose -------------------------------------------------------------------------------
  /// "ippe": OpenCV solvePnP(SOLVEPNP_IPPE_SQUARE) on undistorted normalised corners;
  /// "apriltag": AprilTag's estimate_tag_pose (homography + orthogonal iteration) on the same.
  std::string pose_method = "ippe";
  /// "ippe" only: refine the IPPE pose by Levenberg–Marquardt on the reprojection error.
  bool pose_refine_lm = true;

  void load(params::ParamReader& r);
};

}  // namespace pcvpc::perception
