#pragma once
/// @file
/// Pose of a square tag from its four detected corners (PnP), shared by the perception logic and
/// its tests.
///
/// Tag frame T (AprilTag's estimate_tag_pose convention): origin at the tag centre, x to the right
/// and y down along the printed tag, z into the tag (away from a viewer in front of it). The corner
/// order is AprilTag's detection order, which equals OpenCV's SOLVEPNP_IPPE_SQUARE object points:
///   0: (-s/2,  s/2, 0)  bottom-left      1: ( s/2,  s/2, 0)  bottom-right
///   2: ( s/2, -s/2, 0)  top-right        3: (-s/2, -s/2, 0)  top-left
/// (s = black-border edge). tests/perception/tag_pose_test.cpp checks this against renders.

#include <array>
#include <string>

#include "pcvpc/model/camera.hpp"
#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::perception {

enum class PoseMethod {
  kIppe,      ///< cv::solvePnP(SOLVEPNP_IPPE_SQUARE), identity K, undistorted normalised points
  kAprilTag,  ///< estimate_tag_pose (homography init + orthogonal iteration), same points
};

/// "ippe" / "apriltag" -> PoseMethod; throws std::invalid_argument otherwise.
PoseMethod poseMethodFromString(const std::string& name);

/// Tag-frame corner positions for a tag of black-border edge `tag_size_m` [m], AprilTag order.
std::array<model::Vec3, 4> tagObjectPoints(double tag_size_m);

/// Result of one PnP solve.
struct TagPose {
  bool ok = false;  ///< false when the solver failed or the tag is not in front (t_z ≤ 0)
  model::Vec3 p_c{0, 0, 0};            ///< tag centre in C, p_c^{lc} [m]
  model::Quat q_ct{1, 0, 0, 0};        ///< rotation tag frame T -> C [-]
  double reprojection_error_px = 0.0;  ///< RMS over the 4 corners, in the distorted image [px]
};

/// Solves the tag pose from `corners_px` (distorted image pixels, OpenCV convention: the centre
/// of the top-left pixel is (0, 0); AprilTag order) seen by `camera` (the frame's own
/// intrinsics and lens). The corners are undistorted with undistortPixels() (OpenCV) and
/// the reprojection error is computed through camera.project() (with distortion). `refine_lm`
/// (kIppe only) polishes the IPPE pose with Levenberg–Marquardt on the normalised reprojection
/// error.
TagPose solveTagPose(const std::array<model::Vec2, 4>& corners_px,
                     const model::PinholeCamera& camera, double tag_size_m, PoseMethod method,
                     bool refine_lm = true);

/// Undistorted normalised coordinates (x, y) of distorted pixels, through OpenCV for the lens of
/// `camera`: cv::undistortPoints (plumb-bob with 5, rational with 8 coefficients) or
/// cv::fisheye::undistortPoints (equidistant), iterated to 1e-12 (OpenCV's default five
/// iterations leave ≈0.1 px at the corners of a strong barrel). Each result is checked by
/// projecting it back through the camera; where OpenCV's fixed-point iteration did not converge
/// (it diverges near the corners of a strong barrel) the camera model's Newton inversion answers.
/// NaN for a pixel beyond the lens's reach (no ray in front of the camera).
std::vector<model::Vec2> undistortPixels(const std::vector<model::Vec2>& px,
                                         const model::PinholeCamera& camera);

/// RMS pixel distance between `corners_px` and the projection of the tag corners at pose
/// (p_c, q_ct) [px]; +inf when a corner is not in front of the camera.
double reprojectionErrorPx(const std::array<model::Vec2, 4>& corners_px,
                           const model::PinholeCamera& camera, double tag_size_m,
                           const model::Vec3& p_c, const model::Quat& q_ct);

}  // namespace pcvpc::perception
