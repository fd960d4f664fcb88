#include "pcvpc/model/camera.hpp"

#include <cmath>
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

}  // namespace

PinholeCamera::PinholeCamera(const CameraIntrinsics& k) : k_(k) {}

bool PinholeCamera::hasDistortion() const {
  for (double c : k_.distortion) {
    if (c != 0.0) return true;
  }
  return false;
}

Vec2 PinholeCamera::distort(const Vec2& xy) const {
  if (!hasDistortion()) return xy;
  return distortWithJacobian(k_.distortion, xy, nullptr);
}

Vec2 PinholeCamera::undistort(const Vec2& xy_d) const {
  if (!hasDistortion()) return xy_d;
  // Gauss–Newton (a Newton step on the square 2×2 system) from the distorted point; converges
  // quadratically wherever the distortion is locally invertible (everywhere inside a sane image).
  Vec2 xy = xy_d;
  Eigen::Matrix2d J;
  for (int it = 0; it < 30; ++it) {
    const Vec2 r = distortWithJacobian(k_.distortion, xy, &J) - xy_d;
    const Vec2 step = J.partialPivLu().solve(r);
    xy -= step;
    if (!step.allFinite()) break;
    if (step.squaredNorm() < 1e-32 * (1.0 + xy.squaredNorm())) break;
  }
  return xy;
}

bool PinholeCamera::project(const Vec3& p_c, Vec2* px, Eigen::Matrix<double, 2, 3>* J) const {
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
