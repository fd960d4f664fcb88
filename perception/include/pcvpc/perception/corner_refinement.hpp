#pragma once
/// @file
/// Sub-pixel refinement of the tag corners in undistorted coordinates.
///
/// AprilTag fits straight lines to the black border in the (distorted) image. Under lens
/// distortion the border's edges are curves, so its corners can be off by pixels for a large tag
/// near the image edge. Here each edge is re-measured: points of the current edge are predicted
/// by mapping the straight edge of the undistorted tag back into the image, the intensity step
/// is located along the edge normal (centroid of the dark-to-bright gradient), the edge points
/// are undistorted and a straight line is fitted to each edge in normalised coordinates, where
/// the edges of a planar square really are straight; adjacent lines intersect in the corners.

#include <array>
#include <cstdint>

#include "pcvpc/model/camera.hpp"

namespace pcvpc::perception {

/// Read-only view of a mono8 image.
struct GrayView {
  const std::uint8_t* data = nullptr;
  int width = 0;   ///< [px]
  int height = 0;  ///< [px]
  int stride = 0;  ///< [bytes]
};

struct CornerRefinementResult {
  bool ok = false;                        ///< false: keep the input corners
  std::array<model::Vec2, 4> corners_px;  ///< refined corners, distorted image [px]
  std::array<model::Vec2, 4> corners_xy;  ///< the same, undistorted normalised [-]
  double edge_rms_px = 0.0;  ///< RMS distance of the edge samples from their fitted lines [px]
};

/// Refines `corners_px` (AprilTag order, OpenCV pixel convention, dark border inside a bright
/// border) with `iterations` passes. `cells_across_border` is the number of bit cells along the
/// black-border edge (8 for tag36h11): it bounds the search so it never leaves the border cell.
CornerRefinementResult refineCornersUndistorted(const GrayView& image,
                                                const model::PinholeCamera& camera,
                                                const std::array<model::Vec2, 4>& corners_px,
                                                int cells_across_border, int iterations = 3);

}  // namespace pcvpc::perception
