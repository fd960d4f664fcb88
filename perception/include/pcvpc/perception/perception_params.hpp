#pragma once
/// @file
/// Parameters of the tag perception (AprilTag 3 detector, tag selection, pose checks).
/// YAML keys equal field names; visit() declares each once with its range (config/perception.yaml).

#include <algorithm>
#include <string>
#include <vector>

namespace pcvpc::params {
class ParamReader;
}

namespace pcvpc::perception {

/// Tag detection and PnP settings. Defaults were chosen by measurement (see README / bench).
struct PerceptionParams {
  // Tag
  std::string family = "tag36h11";
  std::vector<int> accepted_ids{0};
  double tag_size_m = 1.0;
  std::vector<double> tag_sizes_m;  ///< empty: tag_size_m for every id; else one per accepted id
  int target_id = -1;               ///< the tag whose feature is published; -1: accepted_ids[0]
  // AprilTag 3 detector (apriltag_detector_t fields of the same name)
  double quad_decimate = 2.0;
  double quad_sigma = 0.0;
  int nthreads = 1;
  bool refine_edges = true;
  double decode_sharpening = 0.25;
  int quad_min_cluster_pixels = 5;
  int quad_min_white_black_diff = 50;
  double quad_max_line_fit_mse = 10.0;
  // Acceptance checks
  double min_decision_margin = 20.0;
  int max_hamming = 1;
  double max_reprojection_error_px = 2.0;
  // Corners
  std::string refine_corners = "always";
  bool rectify_fallback = true;
  // Pose
  std::string pose_method = "ippe";
  bool pose_refine_lm = true;

  /// Declares every field once (key, range, description): params::loadParams, validate, toYaml.
  template <class V>
  void visit(V& v) {
    v.choice("family", family, {"tag36h11", "tag36h10", "tag25h9", "tag16h5"}, "AprilTag family");
    v.field("accepted_ids", accepted_ids, 0, 1000000,
            "tag ids perception measures (TAG tags[]); others are rejected as wrong_id [-]", 1,
            1000);
    v.check("accepted_ids", distinct(accepted_ids), "ids must be distinct");
    v.field("tag_size_m", tag_size_m, 1e-3, 100.0,
            "black-border edge length of the tag (AprilTag \"tagsize\") [m]");
    v.field("tag_sizes_m", tag_sizes_m, 1e-3, 100.0,
            "black-border edge of each accepted id, in the order of accepted_ids; empty: "
            "tag_size_m for every id [m]",
            0, 1000);
    v.check("tag_sizes_m", tag_sizes_m.empty() || tag_sizes_m.size() == accepted_ids.size(),
            "must be empty or have one entry per accepted_ids entry");
    v.field("target_id", target_id, -1, 1000000,
            "the tag whose bearing, distance and pose fill TAG's top-level fields (the estimator's "
            "feature); every other accepted tag is listed in TAG's tags[] only; -1: the first of "
            "accepted_ids [-]");
    v.check("target_id",
            target_id == -1 || std::find(accepted_ids.begin(), accepted_ids.end(), target_id) !=
                                   accepted_ids.end(),
            "must be -1 or one of accepted_ids");
    v.field("quad_decimate", quad_decimate, 1.0, 8.0,
            "quad detection on an image decimated by this factor; 2: 100 % detection down to "
            "24 px tags at ~1 ms, 3 loses small tags [-]");
    v.field("quad_sigma", quad_sigma, 0.0, 10.0,
            "Gaussian blur of the segmentation image, 0 = off [px]");
    v.field("nthreads", nthreads, 1, 64, "detector worker threads [-]");
    v.flag("refine_edges", refine_edges, "snap quad edges to full-resolution gradients");
    v.field("decode_sharpening", decode_sharpening, 0.0, 10.0,
            "sharpening of the sampled payload [-]");
    v.field("quad_min_cluster_pixels", quad_min_cluster_pixels, 0, 100000,
            "smallest connected component considered [px]");
    v.field("quad_min_white_black_diff", quad_min_white_black_diff, 0, 255,
            "tiles with less local contrast are ignored: skips noise texture (8 DN noise: p50 "
            "15 ms at 5, 6 ms at 40, 1.3 ms at 50); tags need more black/white contrast than this "
            "(sim: 220 DN) [grey levels]");
    v.field("quad_max_line_fit_mse", quad_max_line_fit_mse, 0.0, 1000.0,
            "quad edge line-fit MSE limit [px²]");
    v.field("min_decision_margin", min_decision_margin, 0.0, 1000.0,
            "reject decodes with a lower AprilTag decision margin [-]");
    // bits_corrected = 3 builds a quick-decode table of hundreds of MB for tag36h11: not allowed.
    v.field("max_hamming", max_hamming, 0, 2,
            "corrected bits allowed (also the detector's bits_corrected; 3 would build a "
            "quick-decode table of hundreds of MB) [-]");
    v.field("max_reprojection_error_px", max_reprojection_error_px, 1e-3, 1000.0,
            "RMS corner reprojection error limit [px]");
    v.choice("refine_corners", refine_corners, {"off", "distorted", "always"},
             "re-measure the border edges and fit them as straight lines in undistorted "
             "coordinates (corner_refinement.hpp); distorted: only for frames with non-zero "
             "distortion");
    v.flag("rectify_fallback", rectify_fallback,
           "frames with distortion: when the frame itself yields no accepted tag, detect again on "
           "the frame undistorted to a pinhole camera with the same K (strongly bent borders "
           "defeat AprilTag's straight-line quads), then map the corners back and refine them in "
           "the frame");
    v.choice("pose_method", pose_method, {"ippe", "apriltag"},
             "ippe: OpenCV solvePnP(SOLVEPNP_IPPE_SQUARE) on undistorted normalised corners; "
             "apriltag: AprilTag's estimate_tag_pose (homography + orthogonal iteration) on the "
             "same");
    v.flag("pose_refine_lm", pose_refine_lm,
           "ippe only: refine the IPPE pose by Levenberg–Marquardt on the reprojection error");
  }

  static bool distinct(std::vector<int> ids) {
    std::sort(ids.begin(), ids.end());
    return std::adjacent_find(ids.begin(), ids.end()) == ids.end();
  }
  /// The target tag's id: target_id, or accepted_ids[0] when target_id is -1.
  int targetId() const { return target_id >= 0 ? target_id : accepted_ids.front(); }
  /// The black-border edge of accepted id `id` [m] (tag_size_m when tag_sizes_m is empty).
  double tagSizeOf(int id) const;

  /// Loads the fields visit() declares (for containers that read their sections by hand).
  void load(params::ParamReader& r);
  /// Throws params::ConfigError naming the key and range of a field outside visit()'s ranges.
  void validate() const;
};

}  // namespace pcvpc::perception
