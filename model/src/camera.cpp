#include "pcvpc/model/camera.hpp"

#include <unsupported/Eigen/AutoDiff>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace pcvpc::model {

namespace {

/// Plumb-bob distortion of normalised coordinates and its 2×2 Jacobian d(distorted)/d(xy),
/// written exactly as OpenCV's cv::projectPoints (k1, k2, p1, p2, k3).
Vec2 distortWithJacobian(const std::array<double, 5>& k, const Vec2& xy, Eigen::Matrix2d* J) {
  const double k1 = k[0], k2 = k[1], p1 = k[2], p2 = k[3], k3 = k[4];
  const double x = xy.x(), y = xy.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double a1 = 2.0 * x * y;
  const Vec2 out(x * radial + p1 * a1 + p2 * (r2 + 2.0 * x * x),
                 y * radial + p1 * (r2 + 2.0 * y * y) + p2 * a1);
  if (J) {
    // d(radial)/d(r2) and d(r2)/dx = 2x, d(r2)/dy = 2y.
    const double dradial = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);
    const double drx = 2.0 * x * dradial, dry = 2.0 * y * dradial;
    (*J)(0, 0) = radial + x * drx + 2.0 * p1 * y + 6.0 * p2 * x;
    (*J)(0, 1) = x * dry + 2.0 * p1 * x + 2.0 * p2 * y;
    (*J)(1, 0) = y * drx + 2.0 * p1 * x + 2.0 * p2 * y;
    (*J)(1, 1) = radial + y * dry + 6.0 * p1 * y + 2.0 * p2 * x;
  }
  return out;
}

/// θ_d(θ) = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸) of the equidistant lens (cv::fisheye).
template <class T>
T fisheyeThetaD(const std::array<double, 8>& c, const T& theta) {
  const T t2 = theta * theta;
  return theta * (1.0 + t2 * (c[0] + t2 * (c[1] + t2 * (c[2] + t2 * c[3]))));
}

/// Distorted normalised coordinates of the rational (cv::projectPoints with 8 coefficients) or
/// equidistant (cv::fisheye::projectPoints) lens, for the direction (x, y, z) in C.
template <class T>
Eigen::Matrix<T, 2, 1> lensDistort(LensModel model, const std::array<double, 8>& c, const T& x,
                                   const T& y, const T& z) {
  using std::atan2;
  using std::sqrt;
  if (model == LensModel::kEquidistant) {
    const T rho2 = x * x + y * y;
    if (!(rho2 > 1e-300)) return {x / z, y / z};  // on the axis: θ_d / r → 1 / z
    const T rho = sqrt(rho2);
    const T scale = fisheyeThetaD(c, atan2(rho, z)) / rho;
    return {x * scale, y * scale};
  }
  const T xn = x / z, yn = y / z;
  const T r2 = xn * xn + yn * yn;
  const T radial = (1.0 + r2 * (c[0] + r2 * (c[1] + r2 * c[4]))) /
                   (1.0 + r2 * (c[5] + r2 * (c[6] + r2 * c[7])));
  const T a1 = 2.0 * xn * yn;
  return {xn * radial + c[2] * a1 + c[3] * (r2 + 2.0 * xn * xn),
          yn * radial + c[2] * (r2 + 2.0 * yn * yn) + c[3] * a1};
}

/// lensDistort and its 2×3 Jacobian with respect to (x, y, z), by forward-mode automatic
/// differentiation.
Vec2 lensDistortJ(LensModel model, const std::array<double, 8>& c, const Vec3& p,
                  Eigen::Matrix<double, 2, 3>* J) {
  if (J == nullptr) return lensDistort<double>(model, c, p.x(), p.y(), p.z());
  using AD = Eigen::AutoDiffScalar<Eigen::Vector3d>;
  const AD x(p.x(), 3, 0), y(p.y(), 3, 1), z(p.z(), 3, 2);
  const Eigen::Matrix<AD, 2, 1> d = lensDistort<AD>(model, c, x, y, z);
  J->row(0) = d(0).derivatives().transpose();
  J->row(1) = d(1).derivatives().transpose();
  return Vec2(d(0).value(), d(1).value());
}

/// θ with θ_d(θ) = theta_d on the monotonic branch from 0 (Newton from θ = θ_d, as
/// cv::fisheye::undistortPoints); NaN where none exists.
double fisheyeTheta(const std::array<double, 8>& c, double theta_d) {
  double theta = theta_d;
  for (int it = 0; it < 50; ++it) {
    const double t2 = theta * theta;
    const double f = fisheyeThetaD(c, theta) - theta_d;
    const double df = 1.0 + t2 * (3.0 * c[0] + t2 * (5.0 * c[1] + t2 * (7.0 * c[2] + 9.0 * t2 * c[3])));
    if (!(df > 0.0)) return std::nan("");
    const double step = f / df;
    theta -= step;
    if (std::abs(step) < 1e-15 * (1.0 + std::abs(theta))) break;
  }
  if (!(theta >= 0.0) || std::abs(fisheyeThetaD(c, theta) - theta_d) > 1e-9 * (1.0 + theta_d))
    return std::nan("");
  return theta;
}

}  // namespace

const char* lensModelName(LensModel model) {
  switch (model) {
    case LensModel::kRationalPolynomial:
      return "rational_polynomial";
    case LensModel::kEquidistant:
      return "equidistant";
    case LensModel::kPlumbBob:
      break;
  }
  return "plumb_bob";
}

LensModel lensModelFromName(const std::string& name) {
  for (LensModel m :
       {LensModel::kPlumbBob, LensModel::kRationalPolynomial, LensModel::kEquidistant}) {
    if (name == lensModelName(m)) return m;
  }
  throw std::invalid_argument("distortion_model '" + name +
                              "' not one of {plumb_bob, rational_polynomial, equidistant}");
}

LensModel lensModelOf(const CameraIntrinsics& k) { return lensModelFromName(k.distortion_model); }

std::array<double, 8> lensCoefficients(const CameraIntrinsics& k) {
  if (lensModelOf(k) != LensModel::kPlumbBob) return k.distortion_ext;
  std::array<double, 8> c{};
  for (std::size_t i = 0; i < 5; ++i) c[i] = k.distortion[i];
  return c;
}

CameraIntrinsics withLens(CameraIntrinsics k, LensModel model, const std::array<double, 8>& c) {
  k.distortion_model = lensModelName(model);
  k.distortion = {0, 0, 0, 0, 0};
  k.distortion_ext = {0, 0, 0, 0, 0, 0, 0, 0};
  if (model == LensModel::kPlumbBob) {
    for (std::size_t i = 0; i < 5; ++i) k.distortion[i] = c[i];
  } else {
    k.distortion_ext = c;
  }
  return k;
}

PinholeCamera::PinholeCamera(const CameraIntrinsics& k)
    : k_(k), model_(lensModelOf(k)), c_(model::lensCoefficients(k)) {}

bool PinholeCamera::hasDistortion() const {
  if (model_ == LensModel::kEquidistant) return true;
  for (double c : c_) {
    if (c != 0.0) return true;
  }
  return false;
}

Vec2 PinholeCamera::distort(const Vec2& xy) const {
  if (!hasDistortion()) return xy;
  if (model_ == LensModel::kPlumbBob) return distortWithJacobian(k_.distortion, xy, nullptr);
  return lensDistort<double>(model_, c_, xy.x(), xy.y(), 1.0);
}

Vec2 PinholeCamera::undistort(const Vec2& xy_d) const {
  if (!hasDistortion()) return xy_d;
  if (model_ == LensModel::kEquidistant) {
    const double r_d = xy_d.norm();
    if (r_d < 1e-300) return xy_d;
    const double theta = fisheyeTheta(c_, r_d);
    if (!(theta < 0.5 * M_PI)) return Vec2::Constant(std::nan(""));
    return xy_d * (std::tan(theta) / r_d);
  }
  // Gauss–Newton (a Newton step on the square 2×2 system) from the distorted point; converges
  // quadratically wherever the distortion is locally invertible (everywhere inside a sane image).
  Vec2 xy = xy_d;
  Eigen::Matrix2d J;
  Eigen::Matrix<double, 2, 3> J3;
  for (int it = 0; it < 30; ++it) {
    Vec2 r;
    if (model_ == LensModel::kPlumbBob) {
      r = distortWithJacobian(k_.distortion, xy, &J) - xy_d;
    } else {
      r = lensDistortJ(model_, c_, Vec3(xy.x(), xy.y(), 1.0), &J3) - xy_d;
      J = J3.leftCols<2>();
    }
    const Vec2 step = J.partialPivLu().solve(r);
    xy -= step;
    if (!step.allFinite()) break;
    if (step.squaredNorm() < 1e-32 * (1.0 + xy.squaredNorm())) break;
  }
  return xy;
}

bool PinholeCamera::project(const Vec3& p_c, Vec2* px, Eigen::Matrix<double, 2, 3>* J) const {
  if (model_ != LensModel::kPlumbBob) {
    if (model_ == LensModel::kEquidistant ? !(p_c.z() > 0.0 || p_c.head<2>().norm() > 0.0)
                                          : !(p_c.z() > 0.0))
      return false;
    if (!p_c.allFinite()) return false;
    Eigen::Matrix<double, 2, 3> Jd;
    const Vec2 xyd = lensDistortJ(model_, c_, p_c, J ? &Jd : nullptr);
    if (px) *px = Vec2(k_.fx_px * xyd.x() + k_.cx_px, k_.fy_px * xyd.y() + k_.cy_px);
    if (J) {
      J->row(0) = k_.fx_px * Jd.row(0);
      J->row(1) = k_.fy_px * Jd.row(1);
    }
    return true;
  }
  if (!(p_c.z() > 0.0)) return false;
  const double iz = 1.0 / p_c.z();
  const Vec2 xy(p_c.x() * iz, p_c.y() * iz);
  Eigen::Matrix2d Jd = Eigen::Matrix2d::Identity();
  const Vec2 xyd = hasDistortion() ? distortWithJacobian(k_.distortion, xy, J ? &Jd : nullptr) : xy;
  if (px) *px = Vec2(k_.fx_px * xyd.x() + k_.cx_px, k_.fy_px * xyd.y() + k_.cy_px);
  if (J) {
    Eigen::Matrix<double, 2, 3> Jh;  // d(xy)/d(p_c)
    Jh << iz, 0.0, -xy.x() * iz, 0.0, iz, -xy.y() * iz;
    Eigen::Matrix2d F;
    F << k_.fx_px, 0.0, 0.0, k_.fy_px;
    *J = F * Jd * Jh;
  }
  return true;
}

Vec2 PinholeCamera::pixelToNormalised(const Vec2& px) const {
  const Vec2 xyd((px.x() - k_.cx_px) / k_.fx_px, (px.y() - k_.cy_px) / k_.fy_px);
  return undistort(xyd);
}

Vec2 PinholeCamera::normalisedToPixel(const Vec2& xy) const {
  const Vec2 xyd = distort(xy);
  return Vec2(k_.fx_px * xyd.x() + k_.cx_px, k_.fy_px * xyd.y() + k_.cy_px);
}

Vec3 PinholeCamera::unproject(const Vec2& px) const {
  if (model_ == LensModel::kEquidistant) {
    const Vec2 xyd((px.x() - k_.cx_px) / k_.fx_px, (px.y() - k_.cy_px) / k_.fy_px);
    const double r_d = xyd.norm();
    if (r_d < 1e-300) return Vec3::UnitZ();
    const double theta = fisheyeTheta(c_, r_d);
    const Vec2 dir = xyd / r_d;
    return Vec3(std::sin(theta) * dir.x(), std::sin(theta) * dir.y(), std::cos(theta));
  }
  const Vec2 xy = pixelToNormalised(px);
  return Vec3(xy.x(), xy.y(), 1.0).normalized();
}

bool PinholeCamera::inImage(const Vec2& px, double border_px) const {
  // Pixel centres at integers: the image covers [-0.5, W - 0.5] × [-0.5, H - 0.5].
  return px.x() >= -0.5 + border_px && px.x() <= k_.width_px - 0.5 - border_px &&
         px.y() >= -0.5 + border_px && px.y() <= k_.height_px - 0.5 - border_px;
}

CameraMount tiltedUp(const CameraMount& mount, double uptilt_rad) {
  CameraMount out = mount;
  out.q_bc = (Quat(Eigen::AngleAxisd(-uptilt_rad, Vec3::UnitY())) * mount.q_bc).normalized();
  return out;
}

}  // namespace pcvpc::model
