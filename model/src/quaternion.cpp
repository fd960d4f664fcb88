#include "pcvpc/model/quaternion.hpp"

#include <algorithm>
#include <cmath>

namespace pcvpc::model {

Mat4 quatLeft(const Quat& p) {
  Mat4 m;
  m << p.w(), -p.x(), -p.y(), -p.z(),  //
      p.x(), p.w(), -p.z(), p.y(),     //
      p.y(), p.z(), p.w(), -p.x(),     //
      p.z(), -p.y(), p.x(), p.w();
  return m;
}

Mat4 quatRight(const Quat& q) {
  Mat4 m;
  m << q.w(), -q.x(), -q.y(), -q.z(),  //
      q.x(), q.w(), q.z(), -q.y(),     //
      q.y(), -q.z(), q.w(), q.x(),     //
      q.z(), q.y(), -q.x(), q.w();
  return m;
}

Mat3 rotationHomogeneous(const Vec4& q) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  Mat3 r;
  r << w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x),   //
      2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z;
  return r;
}

Eigen::Matrix<double, 3, 4> rotateJacobian(const Vec4& q, const Vec3& v) {
  // q v q* = (w² - |u|²) v + 2 (u·v) u + 2 w (u × v), u = (x, y, z).
  const double w = q[0];
  const Vec3 u = q.tail<3>();
  Eigen::Matrix<double, 3, 4> J;
  J.col(0) = 2 * w * v + 2 * u.cross(v);
  J.rightCols<3>() = -2 * v * u.transpose() +
                     2 * (u.dot(v) * Mat3::Identity() + u * v.transpose()) - 2 * w * skew(v);
  return J;
}

Quat quatExp(const Vec3& theta) {
  const double angle = theta.norm();
  if (angle < 1e-12)
    return Quat(1.0, 0.5 * theta.x(), 0.5 * theta.y(), 0.5 * theta.z()).normalized();
  const Vec3 axis = theta / angle;
  const double s = std::sin(0.5 * angle);
  return Quat(std::cos(0.5 * angle), s * axis.x(), s * axis.y(), s * axis.z());
}

Vec3 quatLog(const Quat& q_in) {
  Quat q = q_in.normalized();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const Vec3 u = q.vec();
  const double s = u.norm();
  if (s < 1e-12) return 2.0 * u;
  const double angle = 2.0 * std::atan2(s, q.w());
  return angle * u / s;
}

Vec3 quatErrorVector(const Quat& q, const Quat& q_ref) {
  const Quat e = q_ref.conjugate() * q;
  const double sign = e.w() < 0 ? -1.0 : 1.0;
  return 2.0 * sign * e.vec();
}

double yawOf(const Quat& q) {
  return std::atan2(2.0 * (q.w() * q.z() + q.x() * q.y()),
                    1.0 - 2.0 * (q.y() * q.y() + q.z() * q.z()));
}

double tiltDeg(const Quat& q_wb) {
  const double z = (q_wb.normalized() * Vec3::UnitZ()).z();
  return std::acos(std::clamp(z, -1.0, 1.0)) * 180.0 / M_PI;
}

Vec3 eulerZyxOf(const Quat& q) {
  const double roll = std::atan2(2.0 * (q.w() * q.x() + q.y() * q.z()),
                                 1.0 - 2.0 * (q.x() * q.x() + q.y() * q.y()));
  const double sp = std::clamp(2.0 * (q.w() * q.y() - q.z() * q.x()), -1.0, 1.0);
  return Vec3(roll, std::asin(sp), yawOf(q));
}

Quat fromEulerZyx(double roll, double pitch, double yaw) {
  return Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
              Eigen::AngleAxisd(roll, Vec3::UnitX()));
}

}  // namespace pcvpc::model
