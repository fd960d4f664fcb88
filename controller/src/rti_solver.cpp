#include "pcvpc/controller/rti_solver.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace pcvpc::controller {
namespace {

// Hard cap on the QP rows' feasibility in the bearing units of the FOV rows (and the input units
// of the bound rows): far below fov_tolerance, so the linearised rows hold.
constexpr double kQpFeasibilityTol = 1e-9;
// Step halvings of the merit line search.
constexpr int kMaxHalvings = 3;

SolverParams coldParams(const SolverParams& p) {
  SolverParams c = p;
  c.algorithm = "slsqp";
  return c;
}

}  // namespace

RtiOcpSolver::RtiOcpSolver(const SolverParams& params, int num_variables, int num_fov_constraints)
    : params_(params),
      nv_(num_variables),
      nfov_(num_fov_constraints),
      block_start_(MoveBlocks(params.move_blocks, num_variables / kNu).starts()),
      qp_(kNu * (static_cast<int>(block_start_.size()) - 1)),
      proj_qp_(kNu * (static_cast<int>(block_start_.size()) - 1)) {
  nz_ = kNu * (static_cast<int>(block_start_.size()) - 1);
  cold_ = std::make_unique<NloptOcpSolver>(NloptOcpSolver::Algorithm::kSlsqp, coldParams(params),
                                           nv_, nfov_);
  x0_bar_.setZero();
  omega0_bar_.setZero();
  u_bar_.setZero(nv_);
  lo_.setZero(nv_);
  hi_.setZero(nv_);
  grad_u_.setZero(nv_);
  g_fov_.setZero(nfov_);
  g_trial_.setZero(nfov_);
  u_trial_.setZero(nv_);
  delta_soc_.setZero(nz_);
  row_z_.setZero(nz_);
  delta_c_.setZero(nz_);
  proj_f_.setZero(nz_);
  g_z_.setZero(nz_);
  hessian_.setZero(nv_, nv_);
  hessian_z_.setZero(nz_, nz_);
  cross_u_.setZero(nv_, kNumParams);
  cross_z_.setZero(nz_, kNumParams);
  fov_p_.setZero(nfov_, kNumParams);
  jac_u_.setZero(nfov_, nv_);
  a_.setZero(nfov_ + 2 * nz_, nz_);
  b_.setZero(nfov_ + 2 * nz_);
  b_static_.setZero(nfov_ + 2 * nz_);
  f_.setZero(nz_);
  delta_.setZero(nz_);
  dp_.setZero(kNumParams);
}

RtiOcpSolver::~RtiOcpSolver() = default;

bool RtiOcpSolver::prepare(OcpProblem& problem, const Eigen::VectorXd& U_warm) {
  prepared_ = false;
  if (problem.numVariables() != nv_ || problem.numFovConstraints() != nfov_ ||
      U_warm.size() != nv_ || !U_warm.allFinite() || !problem.initialState().allFinite()) {
    return false;
  }
  const int N = nv_ / kNu;
  for (int k = 0; k < N; ++k) {
    lo_.segment<kNu>(kNu * k) = problem.inputLower();
    hi_.segment<kNu>(kNu * k) = problem.inputUpper();
  }
  u_bar_ = U_warm.cwiseMax(lo_).cwiseMin(hi_);
  x0_bar_ = problem.initialState();
  omega0_bar_ = problem.initialRate();

  // Gradient, Hessian, FOV rows and parameter derivatives at Ū, all from one rollout.
  const double J = problem.cost(u_bar_.data(), grad_u_.data());
  if (!std::isfinite(J) || !grad_u_.allFinite()) return false;
  problem.gaussNewtonHessian(u_bar_.data(), &hessian_, g_fov_.data(), jac_u_.data());
  problem.parameterSensitivities(u_bar_.data(), &cross_u_, &fov_p_);

  // Into the move-blocked correction: Bᵀ g, Bᵀ H B, Bᵀ ∂²J/∂U∂p, J_fov B.
  MoveBlocks::sumWith(block_start_, grad_u_.data(), g_z_.data());
  for (int c = 0; c < kNumParams; ++c) {
    MoveBlocks::sumWith(block_start_, cross_u_.col(c).data(), cross_z_.col(c).data());
  }
  Eigen::MatrixXd& hb = jac_fov_;  // H B (nv × nz), reused workspace
  hb.resize(nv_, nz_);
  for (int j = 0; j < nz_; ++j) {
    const int b = j / kNu;
    const int i = j % kNu;
    auto col = hb.col(j);
    col.setZero();
    for (int k = block_start_[b]; k < block_start_[b + 1]; ++k) col += hessian_.col(kNu * k + i);
  }
  for (int j = 0; j < nz_; ++j)
    MoveBlocks::sumWith(block_start_, hb.col(j).data(), hessian_z_.col(j).data());
  const double mu = params_.levenberg * hessian_z_.trace() / nz_ + 1e-12;
  hessian_z_.diagonal().array() += mu;
  if (!hessian_z_.allFinite() || !qp_.setHessian(hessian_z_)) return false;

  for (int i = 0; i < nfov_; ++i) {
    MoveBlocks::sumWith(block_start_, jac_u_.row(i).data(), row_z_.data());
    a_.row(i) = row_z_.transpose();
  }
  if (!a_.topRows(nfov_).allFinite() || !fov_p_.allFinite() || !cross_z_.allFinite() ||
      !g_fov_.allFinite()) {
    return false;
  }
  // Bound rows: δ_j ≤ min over the block's intervals of (u_max − Ū), −δ_j ≤ −max(u_min − Ū).
  a_.bottomRows(2 * nz_).setZero();
  for (int j = 0; j < nz_; ++j) {
    const int b = j / kNu;
    const int i = j % kNu;
    double up = HUGE_VAL, low = -HUGE_VAL;
    for (int k = block_start_[b]; k < block_start_[b + 1]; ++k) {
      up = std::min(up, hi_[kNu * k + i] - u_bar_[kNu * k + i]);
      low = std::max(low, lo_[kNu * k + i] - u_bar_[kNu * k + i]);
    }
    a_(nfov_ + j, j) = 1.0;
    b_static_[nfov_ + j] = up;
    a_(nfov_ + nz_ + j, j) = -1.0;
    b_static_[nfov_ + nz_ + j] = -low;
  }
  b_static_.head(nfov_) = -g_fov_;
  prepared_ = true;
  return true;
}

SolveResult RtiOcpSolver::feedbackOnce(OcpProblem& problem, Eigen::VectorXd& U) {
  SolveResult res;
  res.status = SolveStatus::kFailedShifted;
  dp_.head<kNx>() = problem.initialState() - x0_bar_;
  dp_.tail<3>() = problem.initialRate() - omega0_bar_;
  if (!dp_.allFinite()) {
    res.message = "non-finite initial state";
    return res;
  }
  f_.noalias() = g_z_ + cross_z_ * dp_;
  b_ = b_static_;
  b_.head(nfov_).noalias() -= fov_p_ * dp_;
  const QpResult qr = qp_.solve(f_, a_, b_, &delta_, nullptr, kQpFeasibilityTol);
  stats_.qp_iterations += qr.iterations;
  stats_.active_rows = qr.active;
  ++stats_.qps;
  res.evaluations = 1;
  if (qr.status != QpStatus::kOptimal) {
    res.message = std::string("QP ") + toString(qr.status);
    return res;
  }
  // Step acceptance on the exact-penalty merit φ = J + ρ θ, θ = Σ_k max(0, max_i g_k,i): the full
  // Gauss–Newton step when it lowers φ below the warm start's, or (a filter's second test) at
  // least halves an infeasible warm start's θ; else its second-order correction (the FOV
  // rows' linearisation error at the full step moved into their bounds); else the full step
  // halved at most kMaxHalvings times; none acceptable: the warm start itself. Far from the
  // optimum, or where large residuals make the Gauss–Newton model poor, a full step need not
  // descend.
  double theta0 = 0.0;
  const double merit0 = merit(problem, u_bar_, &theta0);
  const auto acceptable = [&](double m, double theta) {
    return std::isfinite(m) && (m <= merit0 + 1e-9 * std::abs(merit0) || !std::isfinite(merit0) ||
                                theta < 0.5 * theta0);
  };
  double theta = 0.0;
  MoveBlocks::expandWith(block_start_, u_bar_, delta_, &U);
  U = U.cwiseMax(lo_).cwiseMin(hi_);
  bool accepted = acceptable(merit(problem, U, &theta), theta);
  stats_.step = 1.0;
  if (!accepted && secondOrderCorrection(problem, U) &&
      acceptable(merit(problem, u_trial_, &theta), theta)) {
    delta_ = delta_soc_;
    U = u_trial_;
    accepted = true;
  }
  double alpha = 0.5;
  for (int h = 0; h < kMaxHalvings && !accepted; ++h, alpha *= 0.5) {
    MoveBlocks::expandWith(block_start_, u_bar_, alpha * delta_, &U);
    U = U.cwiseMax(lo_).cwiseMin(hi_);
    stats_.step = alpha;
    accepted = acceptable(merit(problem, U, &theta), theta);
  }
  if (!accepted) {
    stats_.step = 0.0;
    U = u_bar_;
  }
  delta_c_ = stats_.step * delta_;  // U = Ū + B δ_c (within the bounds: no clamping happened)
  res.cost = problem.cost(U.data(), nullptr);
  if (!U.allFinite() || !std::isfinite(res.cost)) {
    res.message = "non-finite solution";
    return res;
  }
  res.status = SolveStatus::kOk;
  return res;
}

bool RtiOcpSolver::secondOrderCorrection(OcpProblem& problem, const Eigen::VectorXd& U) {
  // e = g(Ū + B δ) − (g + A δ) and b ← b − e: the QP's rows then predict the nonlinear values at
  // the step exactly; re-solved with the same Hessian and gradient.
  problem.fovConstraints(U.data(), g_trial_.data(), nullptr);
  b_.head(nfov_) -= g_trial_ - (a_.topRows(nfov_) * delta_ - b_.head(nfov_));
  delta_soc_ = delta_;
  const QpResult qr = qp_.solve(f_, a_, b_, &delta_soc_, nullptr, kQpFeasibilityTol);
  stats_.qp_iterations += qr.iterations;
  ++stats_.qps;
  if (qr.status != QpStatus::kOptimal) return false;
  stats_.active_rows = qr.active;
  MoveBlocks::expandWith(block_start_, u_bar_, delta_soc_, &u_trial_);
  u_trial_ = u_trial_.cwiseMax(lo_).cwiseMin(hi_);
  return u_trial_.allFinite();
}

bool RtiOcpSolver::feasibilityProjection(OcpProblem& problem, const Eigen::VectorXd& U,
                                         const Eigen::VectorXd& delta_c) {
  // The smallest change of the plan U = Ū + B δ_c, in units of each input's range, that meets the
  // FOV rows linearised at U itself:
  //   min_δ ½ Σ_j n_j ((δ_j − δ_c,j) / r_j)²   s.t.  g(U) + A_U (δ − δ_c) ≤ 0,  input bounds,
  // n_j the intervals of block j, r_j its input's range (so the sum is over every interval of
  // the plan). A_U is the FOV Jacobian at U for the nodes up to the last one over
  // fov_tolerance (one forward-sensitivity sweep), the prepared A for the later nodes. The step
  // is of the order of the violation, so the linearisation error after it is second order in
  // the violation. (The objective's QP with re-linearised rows is not: the prepared Gauss–Newton
  // Hessian is nearly flat along the active rows, and rotated row normals move its minimiser
  // far along them.)
  problem.fovConstraints(U.data(), g_trial_.data(), nullptr);
  int last = 0;
  for (int k = 0; k < nfov_ / kFovPerNode; ++k) {
    if (g_trial_.segment<kFovPerNode>(kFovPerNode * k).maxCoeff() > params_.fov_tolerance) {
      last = k + 1;
    }
  }
  if (last == 0) return false;  // nothing to correct
  problem.fovConstraints(U.data(), g_trial_.data(), jac_u_.data(), last);
  for (int i = 0; i < kFovPerNode * last; ++i) {
    MoveBlocks::sumWith(block_start_, jac_u_.row(i).data(), row_z_.data());
    a_.row(i) = row_z_.transpose();
  }
  if (!a_.topRows(kFovPerNode * last).allFinite() || !g_trial_.allFinite()) return false;
  if (!proj_ready_) {
    proj_metric_.setZero(nz_);
    for (int j = 0; j < nz_; ++j) {
      const int b = j / kNu;
      const int i = j % kNu;
      const double range = problem.inputUpper()[i] - problem.inputLower()[i];
      proj_metric_[j] = (block_start_[b + 1] - block_start_[b]) / std::max(range * range, 1e-12);
    }
    proj_ready_ = proj_qp_.setHessian(proj_metric_.asDiagonal().toDenseMatrix());
    if (!proj_ready_) return false;
  }
  b_.head(nfov_).noalias() = a_.topRows(nfov_) * delta_c - g_trial_;
  proj_f_ = -proj_metric_.cwiseProduct(delta_c);
  delta_soc_ = delta_c;
  const QpResult qr = proj_qp_.solve(proj_f_, a_, b_, &delta_soc_, nullptr, kQpFeasibilityTol);
  stats_.qp_iterations += qr.iterations;
  ++stats_.qps;
  if (qr.status != QpStatus::kOptimal) return false;
  MoveBlocks::expandWith(block_start_, u_bar_, delta_soc_, &u_trial_);
  u_trial_ = u_trial_.cwiseMax(lo_).cwiseMin(hi_);
  return u_trial_.allFinite();
}

double RtiOcpSolver::merit(OcpProblem& problem, const Eigen::VectorXd& U, double* violation) {
  const double J = problem.cost(U.data(), nullptr);
  problem.fovConstraints(U.data(), g_trial_.data(), nullptr);
  double penalty = 0.0;
  for (int k = 0; k < nfov_ / kFovPerNode; ++k) {
    penalty += std::max(0.0, g_trial_.segment<kFovPerNode>(kFovPerNode * k).maxCoeff());
  }
  *violation = penalty;
  return J + params_.fov_penalty_weight * penalty;
}

SolveResult RtiOcpSolver::feedback(OcpProblem& problem, Eigen::VectorXd& U) {
  stats_ = RtiStats{};
  if (!prepared_ || U.size() != nv_) {
    SolveResult r;
    r.status = SolveStatus::kFailedShifted;
    r.message = prepared_ ? "dimension mismatch" : "not prepared";
    return r;
  }
  SolveResult res = feedbackOnce(problem, U);
  // The linearised FOV rows hold; the nonlinear rollout may miss them by the linearisation
  // error. Corrections (feasibilityProjection): the smallest change of the plan that meets the
  // rows re-linearised at the plan, kept while the violation falls. From any step length: the
  // change is of the order of the violation.
  for (int c = 0; c < params_.rti_max_corrections && res.usable(); ++c) {
    const double viol = problem.maxFovViolation(U.data());
    if (viol <= params_.fov_tolerance) break;
    if (!feasibilityProjection(problem, U, delta_c_)) break;
    ++res.evaluations;
    ++stats_.corrections;
    if (!(problem.maxFovViolation(u_trial_.data()) < viol)) break;
    delta_c_ = delta_soc_;
    U = u_trial_;
    res.cost = problem.cost(U.data(), nullptr);
  }
  prepared_ = false;  // a preparation serves one feedback
  return res;
}

SolveResult RtiOcpSolver::solve(OcpProblem& problem, Eigen::VectorXd& U, bool warm_started) {
  if (!warm_started) {
    prepared_ = false;
    stats_ = RtiStats{};
    return cold_->solve(problem, U, false);
  }
  if (!prepare(problem, U)) {
    SolveResult r;
    r.status = SolveStatus::kFailedShifted;
    r.message = "preparation failed (non-finite derivatives or Hessian)";
    stats_ = RtiStats{};
    return r;
  }
  SolveResult res = feedback(problem, U);
  return res;
}

}  // namespace pcvpc::controller
