#include "pcvpc/model/bearing.hpp"

#include <algorithm>
#include <cmath>

namespace pcvpc::model {

Vec3 bearingOf(const Quat& q_cl) { return q_cl * Vec3::UnitZ(); }

Eigen::Matrix<double, 3, 2> tangentBasisOf(const Quat& q_cl) {
  Eigen::Matrix<double, 3, 2> n;
  n.col(0) = q_cl * Vec3::UnitX();
  n.col(1) = q_cl * Vec3::UnitY();
  return n;
}

Vec3 angleAxisBetween(const Vec3& a, const Vec3& b) {
  const Vec3 axis = b.cross(a);
  const double s = axis.norm();
  const double c = std::clamp(b.dot(a), -1.0, 1.0);
  if (s < 1e-15) {
    if (c > 0) return Vec3::Zero();
    // Antiparallel: any axis perpendicular to b.
    Vec3 perp = b.unitOrthogonal();
    return M_PI * perp;
  }
  return std::atan2(s, c) * axis / s;  // = arccos(bᵀa) axis/|axis|, well conditioned
}

Quat bearingQuatFromVector(const Vec3& p_c) {
  return quatExp(angleAxisBetween(p_c.normalized(), Vec3::UnitZ()));
}

Vec2 homogeneous(const Vec3& p) { return Vec2(p.x() / p.z(), p.y() / p.z()); }

Eigen::Matrix<double, 2, 3> homogeneousJacobian(const Vec3& p) {
  const double iz = 1.0 / p.z();
  Eigen::Matrix<double, 2, 3> J;
  J << iz, 0, -p.x() * iz * iz, 0, iz, -p.y() * iz * iz;
  return J;
}

Quat bearingQuatFromImage(const Vec2& s) { return bearingQuatFromVector(Vec3(s.x(), s.y(), 1.0)); }

}  // namespace pcvpc::model
