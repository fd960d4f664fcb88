#include "pcvpc/mavlink/frames.hpp"

#include <cmath>

#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::mavlink {

Quat qWNed() { return Quat(0.0, M_SQRT1_2, M_SQRT1_2, 0.0); }
Quat qBFrd() { return Quat(0.0, 1.0, 0.0, 0.0); }

Vec3 nedToW(const Vec3& v) { return Vec3(v.y(), v.x(), -v.z()); }
Vec3 wToNed(const Vec3& v) { return Vec3(v.y(), v.x(), -v.z()); }
Vec3 frdToB(const Vec3& v) { return Vec3(v.x(), -v.y(), -v.z()); }
Vec3 bToFrd(const Vec3& v) { return Vec3(v.x(), -v.y(), -v.z()); }

Quat attitudeToW(const Quat& q_ned_frd) {
  // q_FRD_B = q_B_FRD⁻¹; a rotation by π is its own inverse up to sign.
  return (qWNed() * q_ned_frd.normalized() * qBFrd().conjugate()).normalized();
}

Quat attitudeToNed(const Quat& q_wb) {
  return (qWNed().conjugate() * q_wb.normalized() * qBFrd()).normalized();
}

double wrapPi(double a) {
  a = std::remainder(a, 2.0 * M_PI);  // [-π, π]
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

double yawW(const Quat& q_wb) { return wrapPi(model::yawOf(q_wb)); }

}  // namespace pcvpc::mavlink
