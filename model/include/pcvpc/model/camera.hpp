#pragma once
/// @file
/// Camera with a lens model — plumb-bob (Brown–Conrady, OpenCV order k1, k2, p1, p2, k3),
/// rational polynomial (k1, k2, p1, p2, k3, k4, k5, k6) or equidistant fisheye (Kannala–Brandt,
/// k1 … k4), each exactly as OpenCV's cv::projectPoints / cv::fisheye::projectPoints define it —
/// and the camera mount on the body. Pixel (u, v): u right, v down, origin at the centre of the
/// top-left pixel (OpenCV convention).

#include <array>
#include <string>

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
  /// "plumb_bob" (reads `distortion`), "rational_polynomial" or "equidistant" (read
  /// `distortion_ext`), as ROS camera_info names the models.
  std::string distortion_model = "plumb_bob";
  /// The coefficients of the other models in OpenCV order: rational k1 k2 p1 p2 k3 k4 k5 k6;
  /// equidistant k1 k2 k3 k4 (θ_d = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸), r = f θ_d), the rest 0.
  std::array<double, 8> distortion_ext{0, 0, 0, 0, 0, 0, 0, 0};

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
    v.choice("distortion_model", distortion_model,
             {"plumb_bob", "rational_polynomial", "equidistant"},
             "lens model (plumb_bob reads distortion, the others distortion_ext)");
    v.field("distortion_ext", distortion_ext, -100.0, 100.0,
            "rational_polynomial k1 k2 p1 p2 k3 k4 k5 k6, or equidistant k1 k2 k3 k4 0 0 0 0 [-]");
  }
};

/// The lens models (ROS camera_info's distortion_model names; image_t's distortion_model values).
enum class LensModel {
  kPlumbBob = 0,            ///< k1 k2 p1 p2 k3 (cv::projectPoints, 5 coefficients)
  kRationalPolynomial = 1,  ///< k1 k2 p1 p2 k3 k4 k5 k6 (cv::projectPoints, 8 coefficients)
  kEquidistant = 2,         ///< k1 k2 k3 k4 (cv::fisheye, 4 coefficients)
};
/// "plumb_bob", "rational_polynomial", "equidistant".
const char* lensModelName(LensModel model);
/// The model named `name`; throws std::invalid_argument for another name.
LensModel lensModelFromName(const std::string& name);
/// The lens of `k` and its coefficients in OpenCV order (plumb-bob: `distortion`, then zeros).
LensModel lensModelOf(const CameraIntrinsics& k);
std::array<double, 8> lensCoefficients(const CameraIntrinsics& k);
/// `k` with the lens set: the model's coefficients in `distortion` (plumb-bob) or
/// `distortion_ext` (the others), the other array zeroed.
CameraIntrinsics withLens(CameraIntrinsics k, LensModel model, const std::array<double, 8>& c);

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
  LensModel lensModel() const { return model_; }
  /// The lens's coefficients in OpenCV order (plumb-bob: k1 k2 p1 p2 k3 0 0 0).
  const std::array<double, 8>& lensCoefficients() const { return c_; }
  /// False only for a plumb-bob or rational lens with all coefficients zero (an equidistant lens
  /// is never a pinhole: its radius grows with θ, not tan θ).
  bool hasDistortion() const;

  /// Applies distortion to normalised coordinates (x, y) -> distorted normalised coordinates
  /// (for the equidistant lens: (θ_d / r) (x, y), r = |(x, y)|, θ = atan r).
  Vec2 distort(const Vec2& xy) const;
  /// Inverts distort() (Gauss–Newton; equidistant: Newton on θ_d(θ)); exact to ≈1e-12 inside the
  /// image. NaN where no ray in front of the camera (θ < 90°) has this image.
  Vec2 undistort(const Vec2& xy_distorted) const;

  /// Projects a point in C to pixels; optional 2×3 Jacobian d(px)/d(p_c). Plumb-bob and rational
  /// lenses need z > 0; the equidistant lens projects any direction but the optical axis's back
  /// (θ = atan2(√(x²+y²), z) < π). Returns false otherwise.
  bool project(const Vec3& p_c, Vec2* px, Eigen::Matrix<double, 2, 3>* J = nullptr) const;
  /// Pixel -> undistorted normalised coordinates (x, y) (so the ray is (x, y, 1)); NaN for an
  /// equidistant pixel at θ ≥ 90° (use unproject()).
  Vec2 pixelToNormalised(const Vec2& px) const;
  /// Undistorted normalised coordinates -> pixel.
  Vec2 normalisedToPixel(const Vec2& xy) const;
  /// Pixel -> unit ray in C (for the equidistant lens also beyond 90° off the axis).
  Vec3 unproject(const Vec2& px) const;
  /// True when the pixel lies inside the image (with an optional border) [px].
  bool inImage(const Vec2& px, double border_px = 0.0) const;

 private:
  CameraIntrinsics k_;
  LensModel model_ = LensModel::kPlumbBob;
  std::array<double, 8> c_{};
};

}  // namespace pcvpc::model
