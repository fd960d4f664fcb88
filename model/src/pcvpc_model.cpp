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

PcvpcModel::PcvpcModel(const CameraMount& mount, double gravity)
    : mount_(mount), gravity_(gravity) {
  mount_.q_bc.normalize();
  R_cb_ = mount_.q_bc.conjugate().toRotationMatrix();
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

namespace {

// Sparsity used below: v̇_w and q̇_wb depend on the state only through q_wb, so rows 0..6 of
// A = ∂f/∂x are non-zero only in the q_wb columns 3..6; rows 7..11 (q_cl, d) are dense. Every
// stage sensitivity S_i = ∂k_i/∂x = A_i (I + a dt S_{i-1}) inherits that pattern.

/// S_next = A + h A S for stage state sensitivities with the pattern above (zero blocks of
/// S_next are left untouched: initialise them once).
void stageStateSensitivity(const StateJacobian& A, const StateJacobian& S, double h,
                           StateJacobian* out) {
  out->block<7, 4>(0, kIdxQwb) = A.block<7, 4>(0, kIdxQwb);
  out->block<7, 4>(0, kIdxQwb).noalias() +=
      h * A.block<7, 4>(0, kIdxQwb).lazyProduct(S.block<4, 4>(kIdxQwb, kIdxQwb));
  out->bottomRows<5>() = A.bottomRows<5>();
  // Columns v (0..2) and q_cl, d (7..11): S is non-zero there only in rows 7..11.
  // (lazyProduct: coefficient-based kernels; Eigen's blocked GEMM path is slower at these sizes.)
  out->block<5, 3>(7, 0).noalias() += h * A.block<5, 5>(7, 7).lazyProduct(S.block<5, 3>(7, 0));
  out->block<5, 5>(7, 7).noalias() += h * A.block<5, 5>(7, 7).lazyProduct(S.block<5, 5>(7, 7));
  out->block<5, 4>(7, kIdxQwb).noalias() +=
      h * A.bottomRows<5>().lazyProduct(S.middleCols<4>(kIdxQwb));
}

/// T_next = B + h A T for stage input sensitivities.
void stageInputSensitivity(const StateJacobian& A, const InputJacobian& B, const InputJacobian& T,
                           double h, InputJacobian* out) {
  *out = B;
  out->topRows<7>().noalias() +=
      h * A.block<7, 4>(0, kIdxQwb).lazyProduct(T.middleRows<4>(kIdxQwb));
  out->bottomRows<5>().noalias() += h * A.bottomRows<5>().lazyProduct(T);
}

}  // namespace

template <bool kWithJacobians>
void PcvpcModel::evaluate(const State& x, const Input& u, State* xd, StateJacobian* A,
                          InputJacobian* B) const {
  const Vec3 v_w = x.segment<3>(kIdxV);
  const Vec4 qwb = x.segment<4>(kIdxQwb);
  const Vec4 qcl = x.segment<4>(kIdxQcl);
  const double d = x[kIdxD];
  const double c = u[kIdxThrust];
  const Vec3 omega_b = u.segment<3>(kIdxOmega);
  const Vec3& p = mount_.p_cb_b;

  // Rotations use the homogeneous form q v q* (and q* v q for the inverse) so that f is a
  // polynomial in the quaternion components; equal to q ⊙ v for unit q. The analytic Jacobians
  // below are the exact derivatives of these polynomials.
  const Mat3 R_wb = rotationHomogeneous(qwb);
  const Vec3 v_b = R_wb.transpose() * v_w + omega_b.cross(p);  // camera-centre velocity in B
  const Vec3 v_c = R_cb_ * v_b;                                // eq. (6)
  const Vec3 omega_c = R_cb_ * omega_b;
  const double lw = qcl[0], lx = qcl[1], ly = qcl[2], lz = qcl[3];
  const Vec3 n(2.0 * (lx * lz + lw * ly), 2.0 * (ly * lz - lw * lx),
               lw * lw - lx * lx - ly * ly + lz * lz);  // q_cl e_z q_cl*, eq. (1)
  const Vec3 nxv = n.cross(v_c);
  const double inv_d = 1.0 / d;
  const Vec3 w = -omega_c - nxv * inv_d;
  const double nw = n.dot(w);
  const Vec3 w_perp = w - nw * n;  // N Nᵀ w (tangent-space projection)

  // v̇_w = q_wb ⊙ (0, 0, c) + g_w
  xd->segment<3>(kIdxV) = c * R_wb.col(2) + Vec3(0.0, 0.0, -gravity_);
  // q̇_wb = ½ q_wb ⊗ (0, ω_b)   (correction (a))
  const double bw = qwb[0], bx = qwb[1], by = qwb[2], bz = qwb[3];
  const double ox = omega_b.x(), oy = omega_b.y(), oz = omega_b.z();
  xd->segment<4>(kIdxQwb) << 0.5 * (-bx * ox - by * oy - bz * oz),
      0.5 * (bw * ox + by * oz - bz * oy), 0.5 * (bw * oy - bx * oz + bz * ox),
      0.5 * (bw * oz + bx * oy - by * ox);
  // q̇_cl = ½ (0, w⊥) ⊗ q_cl   (correction (b))
  const double px = w_perp.x(), py = w_perp.y(), pz = w_perp.z();
  xd->segment<4>(kIdxQcl) << 0.5 * (-px * lx - py * ly - pz * lz),
      0.5 * (px * lw + py * lz - pz * ly), 0.5 * (-px * lz + py * lw + pz * lx),
      0.5 * (px * ly - py * lx + pz * lw);
  // ḋ = -n · v_c
  (*xd)[kIdxD] = -n.dot(v_c);

  if constexpr (kWithJacobians) {
    // Partials of the intermediate quantities.
    // d(R(q)ᵀ v)/dq with R(q)ᵀ v = (w² - |e|²) v + 2 (e·v) e - 2 w (e × v), e = (x, y, z).
    const Vec3 e = qwb.tail<3>();
    Eigen::Matrix<double, 3, 4> d_vb_dq;
    d_vb_dq.col(0) = 2.0 * bw * v_w - 2.0 * e.cross(v_w);
    d_vb_dq.rightCols<3>() = -2.0 * v_w * e.transpose() +
                             2.0 * (e.dot(v_w) * Mat3::Identity() + e * v_w.transpose()) +
                             2.0 * bw * skew(v_w);
    const Mat3 dvc_dv = R_cb_ * R_wb.transpose();
    const Eigen::Matrix<double, 3, 4> dvc_dq = R_cb_ * d_vb_dq;
    const Mat3 dvc_dom = -R_cb_ * skew(p);  // ω × p = -p × ω
    Eigen::Matrix<double, 3, 4> dn_dq;
    dn_dq << 2 * ly, 2 * lz, 2 * lw, 2 * lx,  //
        -2 * lx, -2 * lw, 2 * lz, 2 * ly,     //
        2 * lw, -2 * lx, -2 * ly, 2 * lz;

    // w⊥ = P w with P = I - n nᵀ and w = -ω_c - (n × v_c)/d. Since nᵀ (n × a) = 0 for any n,
    // P skew(n) = skew(n), P (n × v_c) = n × v_c and P skew(v_c) = skew(v_c) - n (n × v_c)ᵀ.
    const Mat3 P = Mat3::Identity() - n * n.transpose();
    const Mat3 G_n =
        (skew(v_c) - n * nxv.transpose()) * inv_d - nw * Mat3::Identity() - n * w.transpose();
    const Mat3 G_v = -skew(n) * inv_d;
    const Vec3 g_d = nxv * (inv_d * inv_d);
    const Mat3 G_om = G_v * dvc_dom - P * R_cb_;
    // q̇_cl = ½ quatRight(q_cl)[:, 1:3] w⊥ (+ ½ quatLeft((0, w⊥)) q_cl for the direct term).
    Eigen::Matrix<double, 4, 3> M;
    M << -lx, -ly, -lz,  //
        lw, lz, -ly,     //
        -lz, lw, lx,     //
        ly, -lx, lw;
    M *= 0.5;
    const Eigen::Matrix<double, 4, 3> MG_v = M * G_v;

    if (A) {
      A->setZero();
      A->block<3, 4>(kIdxV, kIdxQwb) = c * rotateJacobian(qwb, Vec3::UnitZ());
      A->block<4, 4>(kIdxQwb, kIdxQwb) = 0.5 * quatRight(Quat(0.0, ox, oy, oz));
      A->block<4, 3>(kIdxQcl, kIdxV) = MG_v * dvc_dv;
      A->block<4, 4>(kIdxQcl, kIdxQwb) = MG_v * dvc_dq;
      A->block<4, 4>(kIdxQcl, kIdxQcl) = 0.5 * quatLeft(Quat(0.0, px, py, pz)) + M * G_n * dn_dq;
      A->block<4, 1>(kIdxQcl, kIdxD) = M * g_d;
      A->block<1, 3>(kIdxD, kIdxV) = -n.transpose() * dvc_dv;
      A->block<1, 4>(kIdxD, kIdxQwb) = -n.transpose() * dvc_dq;
      A->block<1, 4>(kIdxD, kIdxQcl) = -v_c.transpose() * dn_dq;
    }
    if (B) {
      B->setZero();
      B->block<3, 1>(kIdxV, kIdxThrust) = R_wb.col(2);
      Eigen::Matrix<double, 4, 3> Lq;  // quatLeft(q_wb) without its first column
      Lq << -bx, -by, -bz,             //
          bw, -bz, by,                 //
          bz, bw, -bx,                 //
          -by, bx, bw;
      B->block<4, 3>(kIdxQwb, kIdxOmega) = 0.5 * Lq;
      B->block<4, 3>(kIdxQcl, kIdxOmega) = M * G_om;
      B->block<1, 3>(kIdxD, kIdxOmega) = -n.transpose() * dvc_dom;
    }
  }
}

State PcvpcModel::f(const State& x, const Input& u) const {
  State xd;
  evaluate<false>(x, u, &xd, nullptr, nullptr);
  return xd;
}

void PcvpcModel::jacobians(const State& x, const Input& u, StateJacobian* A,
                           InputJacobian* B) const {
  State xd;
  evaluate<true>(x, u, &xd, A, B);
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

namespace {

/// Derivative of q / |q| with respect to q (4×4): (I - y yᵀ) / |q|, y = q / |q|.
Mat4 normalisationJacobian(const Vec4& q) {
  const double inv = 1.0 / q.norm();
  const Vec4 y = q * inv;
  return (Mat4::Identity() - y * y.transpose()) * inv;
}

}  // namespace

State PcvpcModel::stepWithSensitivities(const State& x, const Input& u, double dt,
                                        StateJacobian* Phi, InputJacobian* Gamma) const {
  // Forward sensitivities of the four RK4 stages: k_i = f(x + a_i dt k_{i-1}, u), so
  // dk_i/dx = A_i (I + a_i dt dk_{i-1}/dx) and dk_i/du = A_i a_i dt dk_{i-1}/du + B_i.
  StateJacobian A;
  InputJacobian B;
  State k1, k2, k3, k4;
  StateJacobian S2 = StateJacobian::Zero(), S3 = StateJacobian::Zero(), S4 = StateJacobian::Zero();
  InputJacobian T2, T3, T4;
  evaluate<true>(x, u, &k1, &A, &B);
  const StateJacobian S1 = A;
  const InputJacobian T1 = B;

  const double h2 = 0.5 * dt;
  evaluate<true>(x + h2 * k1, u, &k2, &A, &B);
  stageStateSensitivity(A, S1, h2, &S2);
  stageInputSensitivity(A, B, T1, h2, &T2);

  evaluate<true>(x + h2 * k2, u, &k3, &A, &B);
  stageStateSensitivity(A, S2, h2, &S3);
  stageInputSensitivity(A, B, T2, h2, &T3);

  evaluate<true>(x + dt * k3, u, &k4, &A, &B);
  stageStateSensitivity(A, S3, dt, &S4);
  stageInputSensitivity(A, B, T3, dt, &T4);

  State xn = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  const double h6 = dt / 6.0;
  StateJacobian Phi_raw = StateJacobian::Identity();
  Phi_raw.noalias() += h6 * (S1 + 2.0 * S2 + 2.0 * S3 + S4);
  InputJacobian Gamma_raw = h6 * (T1 + 2.0 * T2 + 2.0 * T3 + T4);

  // Renormalisation of both quaternions, x⁺_q = q / |q|, and its Jacobian.
  const Mat4 Nwb = normalisationJacobian(xn.segment<4>(kIdxQwb));
  const Mat4 Ncl = normalisationJacobian(xn.segment<4>(kIdxQcl));
  xn.segment<4>(kIdxQwb).normalize();
  xn.segment<4>(kIdxQcl).normalize();
  if (Phi) {
    *Phi = Phi_raw;
    Phi->middleRows<4>(kIdxQwb).noalias() = Nwb.lazyProduct(Phi_raw.middleRows<4>(kIdxQwb));
    Phi->middleRows<4>(kIdxQcl).noalias() = Ncl.lazyProduct(Phi_raw.middleRows<4>(kIdxQcl));
  }
  if (Gamma) {
    *Gamma = Gamma_raw;
    Gamma->middleRows<4>(kIdxQwb).noalias() = Nwb * Gamma_raw.middleRows<4>(kIdxQwb);
    Gamma->middleRows<4>(kIdxQcl).noalias() = Ncl * Gamma_raw.middleRows<4>(kIdxQcl);
  }
  return xn;
}

}  // namespace pcvpc::model
