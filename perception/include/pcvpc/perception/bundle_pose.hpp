#pragma once
/// @file
/// Pose of a landmark made of several tags (a bundle) from the corners of every detected tag at
/// once: one PnP over all of them in the landmark frame L.
///
/// Each tag i of the bundle has its frame T_i at (p_l_i, q_lt_i) in L (T_i's axes as in
/// tag_pose.hpp), so its corner j is X_ij = p_l_i + q_lt_i ⊙ c_j(s_i) in L. The pose (R_cl, t)
/// of L in the camera minimises the weighted reprojection error in undistorted normalised image
/// coordinates,
///     E(R, t) = Σ_i w_i Σ_j ‖π(R X_ij + t) − x_ij‖²,   π(p) = (p_x / p_z, p_y / p_z),
/// by Levenberg–Marquardt on (δθ, δt) with R ← R exp([δθ]×), started from the best of the
/// single-tag poses turned into poses of L (q_cl = q_ct_i ⊗ q_lt_i⁻¹, t = p_c_i − R_cl p_l_i):
/// the one with the lowest E over all corners, which also settles the two-fold ambiguity of a
/// small or distant single tag that every other tag of the bundle contradicts.

#include <array>
#include <vector>

#include "pcvpc/model/camera.hpp"
#include "pcvpc/model/quaternion.hpp"
#include "pcvpc/perception/perception_params.hpp"

namespace pcvpc::perception {

/// One detected tag of the bundle.
struct BundleObservation {
  BundleTag tag;                          ///< id, size and pose in L
  std::array<model::Vec2, 4> corners_px;  ///< detected corners, distorted image, AprilTag order
  double weight = 1.0;                    ///< w_i > 0 [-]
  model::Vec3 p_c = model::Vec3::Zero();  ///< this tag's own PnP: tag centre in C [m]
  model::Quat q_ct = model::Quat::Identity();  ///< this tag's own PnP: T_i -> C
};

struct BundlePose {
  bool ok = false;  ///< false: no observation, a failed solve, or L's origin not in front (z ≤ 0)
  model::Vec3 p_c = model::Vec3::Zero();       ///< L's origin in C [m]
  model::Quat q_cl = model::Quat::Identity();  ///< L -> C
  double reprojection_error_px = 0.0;          ///< RMS over every corner used, distorted image [px]
  /// RMS per observation (same order as the input) [px]; +inf for a corner behind the camera.
  std::vector<double> tag_errors_px;
  int iterations = 0;  ///< Levenberg–Marquardt steps taken [-]
};

/// The corners of `tag` in L, AprilTag order [m].
std::array<model::Vec3, 4> bundleCornersInL(const BundleTag& tag);

/// The landmark pose of a single tag's PnP: (R_ct R_lt⁻¹, p_c − R_cl p_l).
void landmarkPoseFromTag(const BundleTag& tag, const model::Vec3& p_ct_c, const model::Quat& q_ct,
                         model::Vec3* p_cl_c, model::Quat* q_cl);

/// Weight of a tag's corners for bundle_weighting = "edge_length": the mean length of its four
/// border edges in the image [px].
double edgeLengthWeight(const std::array<model::Vec2, 4>& corners_px);

/// Solves the bundle pose from `observations` (at least one; every weight > 0) seen by `camera`.
BundlePose solveBundlePose(const std::vector<BundleObservation>& observations,
                           const model::PinholeCamera& camera, int max_iterations = 20);

}  // namespace pcvpc::perception
