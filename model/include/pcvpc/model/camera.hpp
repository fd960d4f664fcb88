#pragma once
/// @file
/// Pinhole camera with plumb-bob (Brown–Conrady, OpenCV order k1, k2, p1, p2, k3) distortion, and
/// the camera mount on the body. Pixel (u, v): u right, v down, origin at the centre of the
/// top-left pixel (OpenCV convention).

#include <array>

#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::model {

/// Intrinsics. Defaults: 640×480, f = 268.5 px (≈100° horizontal FOV), no distortion (DESIGN §2).
/// Keys, ranges and units: visit().
struct CameraIntrinsics {
  int width_px = 640;
  int height_px = 480;
  double fx_px = 268.5;
  double fy_px = 268.5;
  double cx_px = 319.5;
  double cy_px = 239.5;
  std::array<double, 5> distortion{0, 0, 0, 0, 0};

  /// Declares every field once (key, range, description): params::loadParams, validate, toYaml.
  template <class V>
  void visit(V& v) {
    v.field("width_px", width_px, 1, 100000, "image width [px]");
    v.field("height_px", height_px, 1, 100000, "image height [px]");
    v.field("fx_px", fx_px, 1e-3, 1e6, "focal length x [px]");
    v.field("fy_px", fy_px, 1e-3, 1e6, "focal length y [px]");
    v.field("cx_px", cx_px, -1e6, 1e6, "principal point x [px]");
    v.field("cy_px", cy_px, -1e6, 1e6, "principal point y [px]");
    v.field("distortion", distortion, -100.0, 100.0, "plumb-bob k1, k2, p1, p2, k3 [-]");
  }
};

/// Camera pose on the body. Default forward-looking mount (DESIGN §2).
struct CameraMount {
  Quat q_bc{0.5, -0.5, 0.5, -0.5};
  Vec3 p_cb_b{0.10, 0.0, 0.05};

  template <class V>
  void visit(V& v) {
    v.quaternion("q_bc", q_bc, "camera -> body rotation");
    v.field("p_cb_b", p_cb_b, -10.0, 10.0, "camera centre in B, p_b^{cb} [m]");
  }
};

/// `mount` with its optical axis turned up by `uptilt_rad` about the body's y axis (the camera
/// centre stays): q_bc' = R_y(−uptilt) ⊗ q_bc. A forward camera tilted up, as on racing quadrotors,
/// sees a landmark ahead at the vehicle's height at s_y = tan(uptilt) when level, so the body can
/// pitch towards it by atan(s_y bound) + uptilt before it leaves the top of a |s_y| bound.
CameraMount tiltedUp(const CameraMount& mount, double uptilt_rad);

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
