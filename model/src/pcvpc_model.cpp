#include "pcvpc/model/pcvpc_model.hpp"

#include "pcvpc/model/bearing.hpp"

namespace pcvpc::model {

State packState(const Vec3& v_w, const Quat& q_wb, const Quat& q_cl, double d) {
  State x;
  x.segment<3>(kIdxV) = v_w;
  x.segment<4>(kIdxQwb) = toWxyz(q_wb);
  x.segment<4>(kIdxQcl) = toWxyz(q_cl);
  x[kIdxD] = d;
  return x;
}

StateView unpackState(const State& x) {
  return StateView{x.segment<3>(kIdxV), fromWxyz(Vec4(x.segment<4>(kIdxQwb))),
                   fromWxyz(Vec4(x.segment<4>(kIdxQcl))), x[kIdxD]};
}

Input packInput(double c, const Vec3& omega_b) {
  Input u;
  u << c, omega_b;
  return u;
}

PcvpcModel::PcvpcModel(const CameraMount& mount, double gravity) : mount_(mount), gravity_(gravity) {
  mount_.q_bc.normalize();
}

void PcvpcModel::cameraTwist(const Quat& q_wb, const Vec3& v_w, const Vec3& omega_b, Vec3* v_c,
                             Vec3* omega_c) const {
  // eq. (6)
  const Quat q_cb = mount_.q_bc.conjugate();
  if (v_c) *v_c = q_cb * (q_wb.conjugate() * v_w + omega_b.cross(mount_.p_cb_b));
  if (omega_c) *omega_c = q_cb * omega_b;
}

Vec2 PcvpcModel::compensatedImage(const Quat& q_wb, const Quat& q_cl) const {
  // eq. (9): bearing seen by a virtual camera on a body with identity attitude.
  const Quat q = mount_.q_bc.conjugate() * q_wb * mount_.q_bc * q_cl;
  return homogeneous(bearingOf(q));
}

State PcvpcModel::f(const State& x, const Input& u) const {
  const Vec4 qwb = x.segment<4>(kIdxQwb);
  const Vec4 qcl = x.segment<4>(kIdxQcl);
  const Vec3 v_w = x.segment<3>(kIdxV);
  const double d = x[kIdxD];
  const double c = u[kIdxThrust];
  const Vec3 omega_b = u.segment<3>(kIdxOmega);

  // Rotations use the homogeneous form q v q* so that f is a polynomial in the quaternion
  // components (consistent with the analytic Jacobians; equal to q ⊙ v for unit q).
  const Mat3 R_wb = rotationHomogeneous(qwb);
  const Mat3 R_cb = mount_.q_bc.conjugate().toRotationMatrix();

  State xd;
  xd.segment<3>(kIdxV) = R_wb * Vec3(0, 0, c) + Vec3(0, 0, -gravity_);

  const Quat q_wb = fromWxyz(qwb);
  const Quat q_cl = fromWxyz(qcl);
  xd.segment<4>(kIdxQwb) = 0.5 * toWxyz(q_wb * Quat(0, omega_b.x(), omega_b.y(), omega_b.z()));

  const Vec3 v_c = R_cb * (R_wb.transpose() * v_w + omega_b.cross(mount_.p_cb_b));
  const Vec3 omega_c = R_cb * omega_b;
  const Vec3 n = rotationHomogeneous(qcl) * Vec3::UnitZ();
  const Vec3 w = -omega_c - n.cross(v_c) / d;
  const Vec3 w_perp = w - n.dot(w) * n;
  xd.segment<4>(kIdxQcl) = 0.5 * toWxyz(Quat(0, w_perp.x(), w_perp.y(), w_perp.z()) * q_cl);
  xd[kIdxD] = -n.dot(v_c);
  return xd;
}

State PcvpcModel::step(const State& x, const Input& u, double dt) const {
  const State k1 = f(x, u);
  const State k2 = f(x + 0.5 * dt * k1, u);
  const State k3 = f(x + 0.5 * dt * k2, u);
  const State k4 = f(x + dt * k3, u);
  State xn = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  xn.segment<4>(kIdxQwb).normalize();
  xn.segment<4>(kIdxQcl).normalize();
  return xn;
}

}  // namespace pcvpc::model
