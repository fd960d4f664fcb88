#pragma once
/// @file
/// Pinhole camera with plumb-bob (Brown–Conrady, OpenCV order k1, k2, p1, p2, k3) distortion, and
/// the camera mount on the body. Pixel (u, v): u right, v down, origin at the centre of the
/// top-left pixel (OpenCV convention).

#include <array>

#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::params {
class ParamReader;
}

namespace pcvpc::model {

/// Intrinsics. Defaults: 640×480, f = 268.5 px (≈100° horizontal FOV), no distortion (DESIGN §2).
struct CameraIntrinsics {
  int width_px = 640;                               ///< image width [px]
  int height_px = 480;                              ///< image height [px]
  double fx_px = 268.5;                             ///< focal length x [px]
  double fy_px = 268.5;                             ///< focal length y [px]
  double cx_px = 319.5;                             ///< principal point x [px]
  double cy_px = 239.5;                             ///< principal point y [px]
  std::array<double, 5> distortion{0, 0, 0, 0, 0};  ///< k1, k2, p1, p2, k3 [-]

  void load(params::ParamReader& r);  // keys equal field names; distortion as a list of 5
};

/// Camera pose on the body. Default forward-looking mount (DESIGN §2).
struct CameraMount {
  Quat q_bc{0.5, -0.5, 0.5, -0.5};  ///< camera -> body rotation (w, x, y, z)
  Vec3 p_cb_b{0.10, 0.0, 0.05};     ///< camera centre in B, p_b^{cb} [m]

  void load(params::ParamReader& r);  // keys q_bc [w,x,y,z], p_cb_b
};

class PinholeCamera {
 public:
  explicit PinholeCamera(const CameraIntrinsics& k = CameraIntrinsics());

  const CameraIntrinsics& intrinsics() const { return k_; }
  bool hasDistortion() const;

  /// Applies distortion to normalised coordinates (x, y) -> distorted normalised coordinates.
  Vec2 distort(const Vec2& xy) const;
  /// Inverts distort() by Gauss–Newton; exact to ≈1e-12 inside the image.
  Vec2 undistort(const Vec2& xy_distorted) const;

  /// Projects a point in C (z > 0 required; returns false otherwise) to pixels; optional 2×3
  /// Jacobian d(px)/d(p_c).
  bool project(const Vec3& p_c, Vec2* px, Eigen::Matrix<double, 2, 3>* J = nullptr) const;
  /// Pixel -> undistorted normalised coordinates (x, y) (so the ray is (x, y, 1)).
  Vec2 pixelToNormalised(const Vec2& px) const;
  /// Undistorted normalised coordinates -> pixel.
  Vec2 normalisedToPixel(const Vec2& xy) const;
  /// Pixel -> unit ray in C.
  Vec3 unproject(const Vec2& px) const;
  /// True when the pixel lies inside the image (with an optional border) [px].
  bool inImage(const Vec2& px, double border_px = 0.0) const;

 private:
  CameraIntrinsics k_;
};

}  // namespace pcvpc::model
