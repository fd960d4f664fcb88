#pragma once
/// @file
/// Parameters of the tag perception (AprilTag 3 detector, tag selection, pose checks).
/// YAML keys equal field names; visit() declares each once with its range (config/perception.yaml).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::params {
class ParamReader;
}

namespace pcvpc::perception {

/// One tag of a landmark bundle: its id, black-border edge and pose in the landmark frame L
/// (T -> L; T's axes as in tag_pose.hpp).
struct BundleTag {
  int id = -1;
  double size_m = 0.0;                         ///< [m]
  model::Vec3 p_l = model::Vec3::Zero();       ///< tag centre in L [m]
  model::Quat q_lt = model::Quat::Identity();  ///< T -> L
};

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
  // Landmark bundle (bundle_pose.hpp); empty bundle_ids: off, the target tag is the feature
  std::vector<int> bundle_ids;
  std::vector<double> bundle_poses_l;  ///< 7 per bundle id: p_l x, y, z [m], q_lt w, x, y, z
  std::string bundle_weighting = "edge_cos4";
  double bundle_max_obliquity_deg = 60.0;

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
    v.field("bundle_ids", bundle_ids, 0, 1000000,
            "tags that form one landmark L (each one of accepted_ids, the target among them): "
            "TAG's top level becomes L's pose from one PnP over the corners of every detected "
            "bundle tag; empty: off, the top level is the target tag [-]",
            0, 64);
    v.check("bundle_ids", distinct(bundle_ids), "ids must be distinct");
    v.check("bundle_ids", allAccepted(bundle_ids, accepted_ids),
            "each must be one of accepted_ids");
    v.check("bundle_ids",
            bundle_ids.empty() ||
                std::find(bundle_ids.begin(), bundle_ids.end(), targetIdOr(-1)) != bundle_ids.end(),
            "must contain the target (target_id, or the first of accepted_ids)");
    v.field("bundle_poses_l", bundle_poses_l, -100.0, 100.0,
            "pose of each bundle tag in L, 7 numbers per entry of bundle_ids in its order: "
            "centre p_l (x, y, z) [m], then q_lt (w, x, y, z) T -> L, unit norm [-]",
            0, 7 * 64);
    v.check("bundle_poses_l", bundle_poses_l.size() == 7 * bundle_ids.size(),
            "must have 7 numbers (p_l, q_lt) per entry of bundle_ids");
    v.check("bundle_poses_l", unitQuaternions(bundle_poses_l),
            "each q_lt (numbers 4..7 of an entry) must have unit norm (within 1e-6)");
    v.choice("bundle_weighting", bundle_weighting, {"edge_cos4", "edge_length", "uniform"},
             "weight of a bundle tag's corners in the joint PnP, from its mean border edge L [px] "
             "and its viewing angle θ (normal vs line of sight, from its own PnP): edge_cos4 = "
             "L cos⁴θ (measured corner error ~ 1/cos²θ, and variance ~ 1/L for line fits over L "
             "px), edge_length = L, uniform = 1");
    v.field("bundle_max_obliquity_deg", bundle_max_obliquity_deg, 0.0, 90.0,
            "bundle tags seen at a larger viewing angle θ are left out of the joint PnP while "
            "one within it is measured (measured corner error at 60-70°: 7× that below 30°); "
            "90: never [deg]");
  }

  static bool distinct(std::vector<int> ids) {
    std::sort(ids.begin(), ids.end());
    return std::adjacent_find(ids.begin(), ids.end()) == ids.end();
  }
  static bool allAccepted(const std::vector<int>& ids, const std::vector<int>& accepted) {
    return std::all_of(ids.begin(), ids.end(), [&accepted](int id) {
      return std::find(accepted.begin(), accepted.end(), id) != accepted.end();
    });
  }
  static bool unitQuaternions(const std::vector<double>& poses) {
    for (std::size_t i = 0; i + 7 <= poses.size(); i += 7) {
      const double n2 = poses[i + 3] * poses[i + 3] + poses[i + 4] * poses[i + 4] +
                        poses[i + 5] * poses[i + 5] + poses[i + 6] * poses[i + 6];
      if (!(std::abs(std::sqrt(n2) - 1.0) <= 1e-6)) return false;
    }
    return true;
  }
  /// The target tag's id: target_id, or accepted_ids[0] when target_id is -1.
  int targetId() const { return target_id >= 0 ? target_id : accepted_ids.front(); }
  /// targetId(), or `none` when accepted_ids is empty (visit() checks before the ranges hold).
  int targetIdOr(int none) const {
    return target_id >= 0 ? target_id : (accepted_ids.empty() ? none : accepted_ids.front());
  }
  /// True when bundle_ids is not empty: TAG's top level is the landmark L of the bundle.
  bool bundleOn() const { return !bundle_ids.empty(); }
  /// The bundle's tags (ids, sizes from tagSizeOf, poses from bundle_poses_l), in bundle_ids order.
  std::vector<BundleTag> bundleTags() const;
  /// The black-border edge of accepted id `id` [m] (tag_size_m when tag_sizes_m is empty).
  double tagSizeOf(int id) const;

  /// Loads the fields visit() declares (for containers that read their sections by hand).
  void load(params::ParamReader& r);
  /// Throws params::ConfigError naming the key and range of a field outside visit()'s ranges.
  void validate() const;
};

}  // namespace pcvpc::perception
