#pragma once
/// @file
/// A small, independent ray-casting renderer of one AprilTag for perception tests and benchmarks
/// (not flight code). Each output pixel is the mean of S×S sub-pixel rays; each ray is undistorted
/// with the camera model, intersected with the tag plane and looked up in the tag bitmap from the
/// AprilTag library (nearest cell), so the projection is exact up to the sub-pixel sampling.

#include <array>
#include <cstdint>
#include <vector>

#include "pcvpc/image_t.hpp"
#include "pcvpc/model/camera.hpp"
#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::perception::testing {

struct SyntheticTagScene {
  model::CameraIntrinsics camera;  ///< the frame's intrinsics (and distortion)
  model::Vec3 p_c{0, 0, 5};        ///< tag centre in C [m]
  model::Quat q_ct{1, 0, 0, 0};    ///< tag frame -> C (tag x right, y down, z into the tag)
  double tag_size_m = 1.0;         ///< black-border edge [m]
  int tag_id = 0;                  ///< tag36h11 id
  std::uint8_t background = 110;   ///< grey level outside the tag's white border [-]
  int supersample = 6;             ///< S: S×S rays per pixel [-]
  double blur_sigma_px = 0.0;      ///< Gaussian blur applied to the rendered frame [px]
  double noise_sigma = 0.0;        ///< additive Gaussian noise [grey levels]
  std::uint32_t seed = 1;          ///< noise seed
  std::int64_t utime = 1000000;    ///< frame time [us]
  std::int64_t seq = 0;            ///< frame counter
};

/// q_ct for a tag whose normal (-z_T) points back towards the camera along -bearing, rotated by
/// `roll_rad` about the line of sight and tilted by `yaw_rad` about the tag's vertical axis.
model::Quat facingCameraQuat(const model::Vec3& p_c, double yaw_rad, double roll_rad);

/// One relative camera/tag geometry: the tag pose in the camera frame.
struct TagView {
  model::Vec3 p_c{0, 0, 5};      ///< tag centre in C [m]
  model::Quat q_ct{1, 0, 0, 0};  ///< tag frame -> C
  double distance_m = 5.0;       ///< |p_c| [m]
  double roll_rad = 0.0;         ///< rotation of the tag about the line of sight [rad]
  double tilt_rad = 0.0;         ///< rotation of the tag about its vertical axis [rad]
};

/// Ranges of sampleTagViews().
struct TagViewRanges {
  double min_distance_m = 1.5;
  double max_distance_m = 14.0;
  double max_abs_x = 1.0;   ///< |x / z| of the centre's undistorted normalised coordinates
  double max_abs_y = 0.75;  ///< |y / z|
  double max_abs_roll_rad = 1.0471975511965976;  ///< 60°
  double max_abs_tilt_rad = 0.7;                 ///< ≈ 40°
};

/// `count` deterministic pseudo-random views (uniform in each range).
std::vector<TagView> sampleTagViews(std::uint32_t seed, int count,
                                    const TagViewRanges& ranges = TagViewRanges());

/// Camera pose in W that sees the landmark (p_wl, q_wl) as `view` (tag frame = landmark frame L):
/// q_wc = q_wl ⊗ q_ct⁻¹, p_wc = p_wl − q_wc ⊙ p_c.
void cameraPoseForView(const TagView& view, const model::Vec3& p_wl, const model::Quat& q_wl,
                       model::Vec3* p_wc, model::Quat* q_wc);

/// Shortest edge of a quadrilateral [px].
double minEdgePx(const std::array<model::Vec2, 4>& corners_px);

/// The black-border corners of the tag projected into the distorted image (OpenCV pixel
/// convention), AprilTag order. Returns false when a corner is behind the camera.
bool trueCornersPx(const SyntheticTagScene& scene, std::array<model::Vec2, 4>* corners_px);

/// Renders a mono8 frame (stride = width) with the scene's intrinsics filled in.
image_t renderSyntheticTag(const SyntheticTagScene& scene);

}  // namespace pcvpc::perception::testing
