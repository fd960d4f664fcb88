#include "pcvpc/controller/ocp.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace pcvpc::controller {
namespace {

using model::Mat4;
using model::Vec4;
using Mat34 = Eigen::Matrix<double, 3, 4>;
using Mat23 = Eigen::Matrix<double, 2, 3>;
using Mat24 = Eigen::Matrix<double, 2, 4>;

// Below this optical-axis component the image coordinates [n]_z are evaluated with n_z held at the
// floor: keeps the cost finite for iterates that point the camera away (never at a solution, the
// FOV constraint keeps n_z ≥ n_z_min).
constexpr double kNzFloor = 1e-3;

// n = q ⊙ e_z in the homogeneous form q e_z q* (equal for unit q) and ∂n/∂(w, x, y, z).
inline void bearingWithJacobian(const Vec4& q, Vec3* n, Mat34* J) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  *n << 2.0 * (x * z + w * y), 2.0 * (y * z - w * x), w * w - x * x - y * y + z * z;
  if (J) {
    *J << 2 * y, 2 * z, 2 * w, 2 * x,  //
        -2 * x, -2 * w, 2 * z, 2 * y,  //
        2 * w, -2 * x, -2 * y, 2 * z;
  }
}

// s = [n]_z and ∂s/∂n.
inline void imageWithJacobian(const Vec3& n, Vec2* s, Mat23* J) {
  if (n.z() >= kNzFloor) {
    const double iz = 1.0 / n.z();
    *s << n.x() * iz, n.y() * iz;
    if (J) *J << iz, 0.0, -n.x() * iz * iz, 0.0, iz, -n.y() * iz * iz;
  } else {
    const double iz = 1.0 / kNzFloor;
    *s << n.x() * iz, n.y() * iz;
    if (J) *J << iz, 0.0, 0.0, 0.0, iz, 0.0;
  }
}

inline Vec4 wxyz(const Quat& q) { return Vec4(q.w(), q.x(), q.y(), q.z()); }

}  // namespace

RateLoopLag::RateLoopLag(const Vec3& tau_s, double h_s) {
  for (int i = 0; i < 3; ++i) {
    if (!(tau_s[i] > 0.0)) continue;
    active = true;
    a[i] = std::exp(-h_s / tau_s[i]);
    beta[i] = tau_s[i] / h_s * (1.0 - a[i]);
  }
}

OcpProblem::OcpProblem(const OcpParams& params, const model::CameraMount& mount)
    : params_(params),
      model_(mount),
      n_(std::clamp(params.horizon, 1, kMaxHorizon)),
      dt_(params.dt_s),
      lag_(params.rate_lag_s, params.dt_s) {
  q_bc_ = model_.mount().q_bc.normalized();
  q_cb_ = q_bc_.conjugate();
  q_vw_ = q_cb_;
  u_lo_ << params.thrust_min_m_s2, -params.omega_max_rad_s;
  u_hi_ << params.collectiveMax(), params.omega_max_rad_s;
  const CostWeights& w = params.weights;
  sqrt_r_ << std::sqrt(w.r_thrust_s4_per_m2), w.r_omega_s2_per_rad2.cwiseSqrt();
  const Vec2 qp = params.perception_objective ? Vec2(w.q_p.cwiseSqrt()) : Vec2::Zero();
  sqrt_w_ << w.q_s.cwiseSqrt(), std::sqrt(w.q_d_per_m2), qp, w.q_v_s2_per_m2.cwiseSqrt(),
      w.q_q_per_rad2.cwiseSqrt();
  sqrt_terminal_ = std::sqrt(w.terminal_scale);
  scaling_ = w.q_s_scaling == "distance" ? 0 : (w.q_s_scaling == "reference_distance" ? 1 : 2);
  x0_.setConstant(std::numeric_limits<double>::quiet_NaN());
  cached_u_.resize(numVariables());
  ref_.num_nodes = n_ + 1;
  for (int k = 0; k <= kMaxHorizon; ++k) {
    ref_.s_star[k].setZero();
    ref_.d_star[k] = 2.0;
    ref_.v_star[k].setZero();
    ref_.q_star[k].setIdentity();
    ref_.u_star[k] << model::kGravity, 0.0, 0.0, 0.0;
  }
}

void OcpProblem::setLandmarkFrame(const Quat& q_wl) {
  q_vw_ = q_wl.normalized().conjugate();
  cache_valid_ = false;
}

void OcpProblem::clearLandmarkFrame() {
  q_vw_ = q_cb_;
  cache_valid_ = false;
}

void OcpProblem::setInitialState(const State& x0) {
  x0_ = x0;
  cache_valid_ = false;
}

void OcpProblem::setInitialRate(const Vec3& omega_b) {
  omega0_ = omega_b;
  cache_valid_ = false;
}

void OcpProblem::lagAdjoint(double* v) const {
  if (!lag_.active) return;
  // ω̄_k = β ω_k + (1 − β) u_k, ω_{k+1} = a ω_k + (1 − a) u_k. With ρ_k = ∂/∂ω_k (through every
  // later ω̄): ρ_N = 0, ρ_k = β g̃_k + a ρ_{k+1}, and ∂/∂u_k = (1 − β) g̃_k + (1 − a) ρ_{k+1}.
  for (int i = 0; i < 3; ++i) {
    const double a = lag_.a[i], b = lag_.beta[i];
    double rho = 0.0;
    for (int k = n_ - 1; k >= 0; --k) {
      double& g = v[kNu * k + model::kIdxOmega + i];
      const double gt = g;
      g = (1.0 - b) * gt + (1.0 - a) * rho;
      rho = b * gt + a * rho;
    }
  }
}

bool OcpProblem::cacheHit(const double* U, bool need_sens) const {
  if (!cache_valid_ || (need_sens && !cache_sens_)) return false;
  return std::memcmp(cached_u_.data(), U, sizeof(double) * numVariables()) == 0;
}

void OcpProblem::rollout(const double* U, bool with_sensitivities) {
  if (cacheHit(U, with_sensitivities)) return;
  xs_[0] = x0_;
  Vec3 omega = omega0_.allFinite() ? omega0_ : Vec3::Zero();
  for (int k = 0; k < n_; ++k) {
    Input& u = ua_[k];
    u = lag_.apply(Eigen::Map<const Input>(U + kNu * k), &omega);
    if (with_sensitivities) {
      xs_[k + 1] = model_.stepWithSensitivities(xs_[k], u, dt_, &phi_[k], &gamma_[k]);
    } else {
      xs_[k + 1] = model_.step(xs_[k], u, dt_);
    }
  }
  std::memcpy(cached_u_.data(), U, sizeof(double) * numVariables());
  cache_valid_ = true;
  cache_sens_ = with_sensitivities;
}

void OcpProblem::stateResidual(int k, const State& x, Residual* r, ResidualJacobian* J) const {
  const double wk = k == n_ ? sqrt_terminal_ : 1.0;
  const Vec4 qwb = x.segment<4>(model::kIdxQwb);
  const Vec4 qcl = x.segment<4>(model::kIdxQcl);
  const double d = x[model::kIdxD];
  const Quat Qwb(qwb[0], qwb[1], qwb[2], qwb[3]);
  const Quat Qcl(qcl[0], qcl[1], qcl[2], qcl[3]);

  // Visual servoing with rotational compensation, eq. (8)–(9): q_v = q_vw ⊗ q_wb ⊗ q_bc ⊗ q_cl is
  // linear in q_wb (for fixed q_cl) and in q_cl (for fixed q_wb).
  // A blind node (planned passage with the tag out of view) has no image terms: the bearing may
  // be at or behind the image plane there, where [·]_z is singular.
  const bool blind = ref_.blind[k];
  const Mat4 m_cl = model::quatLeft(q_vw_ * Qwb * q_bc_);  // ∂q_v/∂q_cl
  const Vec4 qv = m_cl * qcl;
  Vec3 nv = Vec3::UnitZ();
  Mat34 dnv = Mat34::Zero();
  Vec2 sv = Vec2::Zero();
  Mat23 dsv = Mat23::Zero();
  if (!blind) {
    bearingWithJacobian(qv, &nv, J ? &dnv : nullptr);
    imageWithJacobian(nv, &sv, J ? &dsv : nullptr);
  }
  const Vec2 es = blind ? Vec2::Zero() : Vec2(sv - ref_.s_star[k]);
  double sigma = 1.0;
  if (scaling_ == 0) sigma = d;
  if (scaling_ == 1) sigma = ref_.d_star[k];
  const Vec2 ws = wk * sqrt_w_.head<2>();

  // Perception, eq. (10).
  Vec3 n = Vec3::UnitZ();
  Mat34 dn = Mat34::Zero();
  Vec2 s = Vec2::Zero();
  Mat23 ds = Mat23::Zero();
  if (!blind) {
    bearingWithJacobian(qcl, &n, J ? &dn : nullptr);
    imageWithJacobian(n, &s, J ? &ds : nullptr);
  }

  // Attitude error, eq. (11): e = q*⁻¹ ⊗ q_wb is linear in q_wb.
  const Mat4 m_att = model::quatLeft(ref_.q_star[k].conjugate());
  const Vec4 e = m_att * qwb;
  const double sgn = e[0] < 0.0 ? -2.0 : 2.0;

  Residual& rr = *r;
  rr.segment<2>(0) = ws.cwiseProduct(sigma * es);
  rr[2] = wk * sqrt_w_[2] * (d - ref_.d_star[k]);
  rr.segment<2>(3) = wk * sqrt_w_.segment<2>(3).cwiseProduct(s);
  rr.segment<3>(5) =
      wk * sqrt_w_.segment<3>(5).cwiseProduct(x.segment<3>(model::kIdxV) - ref_.v_star[k]);
  rr.segment<3>(8) = wk * sqrt_w_.segment<3>(8).cwiseProduct(sgn * e.tail<3>());
  if (!J) return;

  ResidualJacobian& JJ = *J;
  JJ.setZero();
  const Mat4 m_wb = model::quatLeft(q_vw_) * model::quatRight(q_bc_ * Qcl);  // ∂q_v/∂q_wb
  const Mat24 dsv_dqv = dsv * dnv;
  JJ.block<2, 4>(0, model::kIdxQwb) = ws.asDiagonal() * (sigma * dsv_dqv * m_wb);
  JJ.block<2, 4>(0, model::kIdxQcl) = ws.asDiagonal() * (sigma * dsv_dqv * m_cl);
  if (scaling_ == 0) JJ.block<2, 1>(0, model::kIdxD) = ws.cwiseProduct(es);
  JJ(2, model::kIdxD) = wk * sqrt_w_[2];
  JJ.block<2, 4>(3, model::kIdxQcl) = (wk * sqrt_w_.segment<2>(3)).asDiagonal() * (ds * dn);
  for (int i = 0; i < 3; ++i) JJ(5 + i, model::kIdxV + i) = wk * sqrt_w_[5 + i];
  JJ.block<3, 4>(8, model::kIdxQwb) =
      (wk * sgn * sqrt_w_.segment<3>(8)).asDiagonal() * m_att.bottomRows<3>();
}

double OcpProblem::inputCost(int k, const Input& u, Input* grad) const {
  const Input du = u - ref_.u_star[k];
  const Input r = sqrt_r_.cwiseProduct(du);
  if (grad) *grad = 2.0 * sqrt_r_.cwiseProduct(r);
  return r.squaredNorm();
}

double OcpProblem::cost(const double* U, double* grad) {
  rollout(U, grad != nullptr);
  double J = 0.0;
  Residual r;
  if (!grad) {
    for (int k = 1; k <= n_; ++k) {
      stateResidual(k, xs_[k], &r, nullptr);
      J += r.squaredNorm();
    }
    for (int k = 0; k < n_; ++k) J += inputCost(k, Eigen::Map<const Input>(U + kNu * k), nullptr);
    return J;
  }
  // Adjoint sweep: λ_N = ∇ℓ_N, λ_k = ∇ℓ_k + Φ_kᵀ λ_{k+1}; ∂J/∂u_k = ∇_u ℓ_k + Γ_kᵀ λ_{k+1}.
  // The dynamics' part is w.r.t. the applied inputs: carried to the commands (lagAdjoint) before
  // the regulariser's, which is on the commands, is added.
  ResidualJacobian Jr;
  State lambda = State::Zero();
  for (int k = n_; k >= 1; --k) {
    stateResidual(k, xs_[k], &r, &Jr);
    J += r.squaredNorm();
    State g = 2.0 * Jr.transpose() * r;
    if (k < n_) g.noalias() += phi_[k].transpose() * lambda;
    lambda = g;
    Eigen::Map<Input>(grad + kNu * (k - 1)).noalias() = gamma_[k - 1].transpose() * lambda;
  }
  lagAdjoint(grad);
  for (int k = 0; k < n_; ++k) {
    Input gu;
    J += inputCost(k, Eigen::Map<const Input>(U + kNu * k), &gu);
    Eigen::Map<Input>(grad + kNu * k) += gu;
  }
  return J;
}

void OcpProblem::fovAt(const State& x, FovValues* g, FovJacobian* J) const {
  Vec3 n;
  Mat34 dn;
  bearingWithJacobian(x.segment<4>(model::kIdxQcl), &n, J ? &dn : nullptr);
  const Vec2& smax = params_.s_max;
  const Vec2& smin = params_.s_min;
  *g << n.x() - smax.x() * n.z(), smin.x() * n.z() - n.x(), n.y() - smax.y() * n.z(),
      smin.y() * n.z() - n.y(), params_.n_z_min - n.z();
  if (J) {
    Eigen::Matrix<double, kFovPerNode, 3> gn;
    gn << 1, 0, -smax.x(),  //
        -1, 0, smin.x(),    //
        0, 1, -smax.y(),    //
        0, -1, smin.y(),    //
        0, 0, -1;
    *J = gn * dn;
  }
}

void OcpProblem::fovAtNode(int k, const State& x, FovValues* g, FovJacobian* J) const {
  if (ref_.blind[static_cast<std::size_t>(k)]) {
    g->setConstant(-1.0);
    if (J) J->setZero();
    return;
  }
  fovAt(x, g, J);
}

void OcpProblem::fovConstraints(const double* U, double* g, double* jac, int jac_last_node) {
  rollout(U, jac != nullptr);
  FovValues gk;
  FovJacobian Jq;
  const int last = std::min(jac_last_node, n_);
  for (int k = 1; k <= n_; ++k) {
    const bool want_jac = jac != nullptr && k <= last;
    fovAtNode(k, xs_[k], &gk, want_jac ? &Jq : nullptr);
    Eigen::Map<FovValues>(g + kFovPerNode * (k - 1)) = gk;
    if (!want_jac) continue;
    // Forward sensitivities: ∂x_k/∂u_j = Φ_{k-1} ∂x_{k-1}/∂u_j (j < k-1), ∂x_k/∂u_{k-1} = Γ_{k-1}.
    const model::StateJacobian& phi = phi_[k - 1];
    for (int j = 0; j + 1 < k; ++j) {
      const model::InputJacobian t = phi * sens_[j];
      sens_[j] = t;
    }
    sens_[k - 1] = gamma_[k - 1];
    fovJacobianRows(k, Jq, jac);
  }
}

void OcpProblem::fovJacobianRows(int k, const FovJacobian& Jq, double* jac) {
  const int nv = numVariables();
  using RowBlock = Eigen::Matrix<double, kFovPerNode, Eigen::Dynamic, Eigen::RowMajor>;
  Eigen::Map<RowBlock> rows(jac + static_cast<std::ptrdiff_t>(kFovPerNode) * (k - 1) * nv,
                            kFovPerNode, nv);
  for (int j = 0; j < k; ++j) {
    rows.block<kFovPerNode, kNu>(0, kNu * j).noalias() =
        Jq * sens_[j].middleRows<4>(model::kIdxQcl);
  }
  rows.rightCols(nv - kNu * k).setZero();  // causality: u_j, j ≥ k, does not reach node k
  if (lag_.active) {
    for (int i = 0; i < kFovPerNode; ++i) {
      lagAdjoint(jac + (static_cast<std::ptrdiff_t>(kFovPerNode) * (k - 1) + i) * nv);
    }
  }
}

void OcpProblem::gaussNewtonHessian(const double* U, Eigen::MatrixXd* H, double* fov_g,
                                    double* fov_jac) {
  // H = Σ_k S_kᵀ W_k S_k + 2R with W_k = 2 J_rᵀ J_r and S_k = ∂x_k/∂U. With the backward curvature
  // M_k = W_k + Φ_kᵀ M_{k+1} Φ_k: H_ij = (∂x_{j+1}/∂u_i)ᵀ M_{j+1} Γ_j for i ≤ j.
  rollout(U, true);
  const int nv = numVariables();
  H->setZero(nv, nv);
  Residual r;
  ResidualJacobian Jr;
  for (int k = n_; k >= 1; --k) {
    stateResidual(k, xs_[k], &r, &Jr);
    curv_[k].noalias() = 2.0 * Jr.transpose() * Jr;
    if (k < n_) {
      const model::StateJacobian mp = curv_[k + 1] * phi_[k];
      curv_[k].noalias() += phi_[k].transpose() * mp;
    }
  }
  for (int j = 0; j < n_; ++j) {
    // sens_[i] = ∂x_{j+1}/∂u_i for i ≤ j.
    const model::StateJacobian& phi = phi_[j];
    for (int i = 0; i < j; ++i) {
      const model::InputJacobian t = phi * sens_[i];
      sens_[i] = t;
    }
    sens_[j] = gamma_[j];
    if (fov_g && fov_jac) {
      // The FOV rows of node j + 1 from the same sensitivities (fovConstraints' values and rows).
      FovValues g;
      FovJacobian Jq;
      fovAtNode(j + 1, xs_[j + 1], &g, &Jq);
      Eigen::Map<FovValues>(fov_g + kFovPerNode * j) = g;
      fovJacobianRows(j + 1, Jq, fov_jac);
    }
    const model::InputJacobian q = curv_[j + 1] * gamma_[j];
    for (int i = 0; i <= j; ++i) {
      H->block<kNu, kNu>(kNu * j, kNu * i).noalias() = q.transpose() * sens_[i];  // H_ji = H_ijᵀ
    }
  }
  H->triangularView<Eigen::StrictlyUpper>() = H->transpose();
  if (lag_.active) {
    // w.r.t. the applied inputs so far: Lᵀ H̃ L = Lᵀ (Lᵀ H̃)ᵀ, column by column (H̃ symmetric).
    for (int c = 0; c < nv; ++c) lagAdjoint(H->col(c).data());
    H->transposeInPlace();
    for (int c = 0; c < nv; ++c) lagAdjoint(H->col(c).data());
  }
  for (int j = 0; j < n_; ++j) {
    H->block<kNu, kNu>(kNu * j, kNu * j).diagonal() += 2.0 * sqrt_r_.cwiseAbs2();
  }
}

void OcpProblem::parameterSensitivities(const double* U, Eigen::MatrixXd* cross,
                                        Eigen::MatrixXd* fov) {
  rollout(U, true);
  using RateJacobian = Eigen::Matrix<double, 3, kNumParams>;
  using InputParamJacobian = Eigen::Matrix<double, kNu, kNumParams>;
  cross->resize(numVariables(), kNumParams);
  fov->resize(numFovConstraints(), kNumParams);
  // Forward: T_0 = [I 0]; the lagged rate ω_k = a^k ω_0 + (terms in U), so the applied rate of
  // interval k moves with ω_0 by β a^k: T_{k+1} = Φ_k T_k + Γ_k E_k, E_k = ∂ũ_k/∂p.
  ParamSens& T = param_sens_;
  T[0].setZero();
  T[0].leftCols<kNx>().setIdentity();
  RateJacobian omega = RateJacobian::Zero();
  omega.rightCols<3>().setIdentity();
  InputParamJacobian E = InputParamJacobian::Zero();
  FovValues g;
  FovJacobian Jq;
  for (int k = 0; k < n_; ++k) {
    T[k + 1].noalias() = phi_[k] * T[k];
    if (lag_.active) {
      E.bottomRows<3>() = lag_.beta.asDiagonal() * omega;
      T[k + 1].noalias() += gamma_[k] * E;
      omega = lag_.a.asDiagonal() * omega;
    }
    fovAtNode(k + 1, xs_[k + 1], &g, &Jq);
    fov->block<kFovPerNode, kNumParams>(kFovPerNode * k, 0).noalias() =
        Jq * T[k + 1].middleRows<4>(model::kIdxQcl);
  }
  // Backward: ∂²J_GN/∂ũ_j∂p = Σ_{k>j} S_kjᵀ W_k T_k = Γ_jᵀ Y_{j+1} with Y_k = W_k T_k + Φ_kᵀ
  // Y_{k+1} (ω_0 also moves the later applied inputs, so this is not Γ_jᵀ M_{j+1} T_{j+1}).
  Residual r;
  ResidualJacobian Jr;
  Eigen::Matrix<double, kNx, kNumParams> Y, WT;
  for (int k = n_; k >= 1; --k) {
    stateResidual(k, xs_[k], &r, &Jr);
    const Eigen::Matrix<double, kNumResiduals, kNumParams> JT = Jr * T[k];
    WT.noalias() = 2.0 * Jr.transpose() * JT;
    if (k < n_) WT.noalias() += phi_[k].transpose() * Y;
    Y = WT;
    cross->block<kNu, kNumParams>(kNu * (k - 1), 0).noalias() = gamma_[k - 1].transpose() * Y;
  }
  for (int c = 0; c < kNumParams; ++c) lagAdjoint(cross->col(c).data());
}

CostTerms OcpProblem::costTerms(const double* U) {
  rollout(U, false);
  CostTerms t;
  Residual r;
  for (int k = 1; k <= n_; ++k) {
    stateResidual(k, xs_[k], &r, nullptr);
    t.visual += r.head<3>().squaredNorm();
    t.perception += r.segment<2>(3).squaredNorm();
    t.action += r.tail<6>().squaredNorm();
  }
  for (int k = 0; k < n_; ++k)
    t.input += inputCost(k, Eigen::Map<const Input>(U + kNu * k), nullptr);
  return t;
}

double OcpProblem::maxFovViolation(const double* U) {
  rollout(U, false);
  double worst = -std::numeric_limits<double>::infinity();
  FovValues g;
  for (int k = 1; k <= n_; ++k) {
    fovAtNode(k, xs_[k], &g, nullptr);
    worst = std::max(worst, g.maxCoeff());
  }
  return worst;
}

Vec2 OcpProblem::imageOf(const State& x) {
  Vec3 n;
  bearingWithJacobian(x.segment<4>(model::kIdxQcl), &n, nullptr);
  return Vec2(n.x() / n.z(), n.y() / n.z());
}

double OcpProblem::minImageMargin(const double* U) {
  rollout(U, false);
  double margin = std::numeric_limits<double>::infinity();
  for (int k = 1; k <= n_; ++k) {
    if (ref_.blind[static_cast<std::size_t>(k)]) continue;  // released: no margin to keep
    Vec3 n;
    bearingWithJacobian(xs_[k].segment<4>(model::kIdxQcl), &n, nullptr);
    if (!(n.z() > 0.0)) return -1.0;
    const Vec2 s(n.x() / n.z(), n.y() / n.z());
    const Vec2 hi = params_.s_max - s;
    const Vec2 lo = s - params_.s_min;
    margin = std::min({margin, hi.minCoeff(), lo.minCoeff()});
  }
  return margin;
}

}  // namespace pcvpc::controller
