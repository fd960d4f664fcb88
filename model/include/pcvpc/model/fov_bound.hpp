#pragma once
/// @file
/// The controller's hard FOV bound s_min ≤ [n]_z ≤ s_max is a rectangle in normalised pinhole
/// coordinates (DESIGN §5). Through a lens that rectangle is not the image: the image border,
/// undistorted, is a curve (a barrel lens's bows inwards at the edge midpoints, a fisheye's runs
/// off to infinity as its rays approach 90°). lensFovBound finds the largest rectangle, centred as
/// the configured bound is and no wider than it on either axis, inside the undistorted image, so
/// that every bearing the controller allows is one the camera sees.

#include <string>

#include "pcvpc/model/camera.hpp"

namespace pcvpc::model {

/// The FOV bound after clamping to a lens, and how it was found.
struct LensFovBound {
  Vec2 s_min{0, 0};  ///< lower bound (x, y), normalised pinhole coordinates [-]
  Vec2 s_max{0, 0};  ///< upper bound [-]
  bool clamped = false;  ///< the configured bound reached outside the undistorted image
  /// The rectangle's half-widths the undistorted image allows about the bound's centre when the
  /// configured bound does not limit them (largest area, axis-aligned) [-].
  Vec2 lens_half_width{0, 0};
  /// Empty, or one line naming the configured and the clamped bound and the lens.
  std::string warning;
};

/// Clamps [s_min, s_max] to the largest axis-aligned rectangle with the same centre that lies
/// inside the undistorted image of `camera`: the border of the image (pixel edges, the image
/// covering [-0.5, W-0.5] × [-0.5, H-0.5]) is sampled every `step_px` pixels and unprojected
/// through the lens; rays with z ≤ 0 (a fisheye beyond 180°) have no pinhole image and bound
/// nothing. The rectangle (of largest area with half-widths at most the configured ones) is the
/// largest that no border sample falls strictly inside; it contains the centre's ray, so it lies
/// inside the image. Without distortion the configured bound is returned unless it leaves the
/// image. Throws std::invalid_argument when the bound's centre is outside the image.
LensFovBound lensFovBound(const PinholeCamera& camera, const Vec2& s_min, const Vec2& s_max,
                          double step_px = 0.25);

}  // namespace pcvpc::model
