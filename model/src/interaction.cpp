#include "pcvpc/model/interaction.hpp"

namespace pcvpc::model {

Eigen::Matrix<double, 2, 6> pointInteractionMatrix(double x, double y, double Z) {
  const double iz = 1.0 / Z;
  Eigen::Matrix<double, 2, 6> L;
  L << -iz, 0.0, x * iz, x * y, -(1.0 + x * x), y,  //
      0.0, -iz, y * iz, 1.0 + y * y, -x * y, -x;
  return L;
}

Vec3 homogeneousFeatureRate(const Vec3& h, const Vec3& v_c, const Vec3& omega_c) {
  const double x = h.x(), y = h.y(), Z = h.z();
  Eigen::Matrix<double, 6, 1> twist;
  twist << v_c, omega_c;
  const Vec2 s_dot = pointInteractionMatrix(x, y, Z) * twist;
  // Static point P = Z (x, y, 1) in C: Ṗ = -v_c - ω_c × P, whose z row is the depth rate.
  const double Z_dot = -v_c.z() - omega_c.x() * y * Z + omega_c.y() * x * Z;
  return Vec3(s_dot.x(), s_dot.y(), Z_dot);
}

Vec3 homogeneousFeatureStep(const Vec3& h, const Vec3& v_c, const Vec3& omega_c, double dt) {
  const Vec3 k1 = homogeneousFeatureRate(h, v_c, omega_c);
  const Vec3 k2 = homogeneousFeatureRate(h + 0.5 * dt * k1, v_c, omega_c);
  const Vec3 k3 = homogeneousFeatureRate(h + 0.5 * dt * k2, v_c, omega_c);
  const Vec3 k4 = homogeneousFeatureRate(h + dt * k3, v_c, omega_c);
  return h + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

}  // namespace pcvpc::model
