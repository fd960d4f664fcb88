#include "pcvpc/controller/penalty_solver.hpp"

#include <nlopt.hpp>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pcvpc::controller {
namespace {

// Returned for a non-finite objective or constraint: makes SLSQP's line search back off.
constexpr double kBadCost = 1e30;
constexpr double kBadConstraint = 1e3;
// Upper bound of a slack (bearing units): far beyond any violation a plan can have.
constexpr double kMaxSlack = 100.0;

}  // namespace

PenaltyOcpSolver::PenaltyOcpSolver(const SolverParams& params, int num_variables, int horizon)
    : params_(params), nv_(num_variables), n_(horizon) {
  block_start_ = MoveBlocks(params_.move_blocks, n_).starts();
  nz_ = kNu * numBlocks();
  const unsigned n = static_cast<unsigned>(nz_ + n_);
  opt_ = std::make_unique<nlopt::opt>(nlopt::LD_SLSQP, n);
  opt_->set_min_objective(&PenaltyOcpSolver::objectiveThunk, this);
  opt_->set_ftol_rel(params_.ftol_rel);
  opt_->set_xtol_abs(params_.xtol_abs);
  opt_->set_maxtime(params_.maxtime_s);
  opt_->set_maxeval(params_.penalty_maxeval);
  tol_.assign(static_cast<std::size_t>(kFovPerNode * n_ + 2 * nz_), 1e-9);
  std::fill(tol_.begin(), tol_.begin() + kFovPerNode * n_, params_.fov_tolerance);
  opt_->add_inequality_mconstraint(&PenaltyOcpSolver::constraintThunk, this, tol_);
  u0_.setZero(nv_);
  u_.setZero(nv_);
  delta_.setZero(nz_);
  grad_u_.setZero(nv_);
  g_.setZero(kFovPerNode * n_);
  ub_.setZero(nz_);
  lb_.setZero(nz_);
  jac_.setZero(kFovPerNode * n_, nv_);
  jb_.setZero(nz_, 1);
  x_.assign(n, 0.0);
  lo_.assign(n, -HUGE_VAL);
  hi_.assign(n, HUGE_VAL);
}

PenaltyOcpSolver::~PenaltyOcpSolver() = default;

void PenaltyOcpSolver::toInputs(const double* x) {
  delta_.noalias() = T_ * Eigen::Map<const Eigen::VectorXd>(x, nz_);
  MoveBlocks::expandWith(block_start_, u0_, delta_, &u_);
}

void PenaltyOcpSolver::sumOverBlocks(const double* per_interval, double* per_block) const {
  MoveBlocks::sumWith(block_start_, per_interval, per_block);
}

double PenaltyOcpSolver::objectiveThunk(unsigned n, const double* x, double* grad, void* data) {
  auto* self = static_cast<PenaltyOcpSolver*>(data);
  self->toInputs(x);
  const double rho_t = self->params_.fov_penalty_weight * kSlackScale;
  const double J = self->problem_->cost(self->u_.data(), grad ? self->grad_u_.data() : nullptr);
  if (!std::isfinite(J) || (grad && !self->grad_u_.allFinite())) {
    if (grad) Eigen::Map<Eigen::VectorXd>(grad, n).setZero();
    return kBadCost;
  }
  double f = J;
  for (int k = 0; k < self->n_; ++k) f += rho_t * x[self->nz_ + k];
  if (grad) {
    Eigen::Map<Eigen::VectorXd> gz(grad, self->nz_);
    self->sumOverBlocks(self->grad_u_.data(), grad);  // Bᵀ ∇J
    gz = self->T_.transpose() * gz.eval();            // Tᵀ Bᵀ ∇J
    for (int k = 0; k < self->n_; ++k) grad[self->nz_ + k] = rho_t;
  }
  return f;
}

void PenaltyOcpSolver::constraintThunk(unsigned m, double* c, unsigned n, const double* x,
                                       double* grad, void* data) {
  auto* self = static_cast<PenaltyOcpSolver*>(data);
  const int nz = self->nz_, nf = kFovPerNode * self->n_;
  self->toInputs(x);
  self->problem_->fovConstraints(self->u_.data(), self->g_.data(),
                                 grad ? self->jac_.data() : nullptr);
  for (int i = 0; i < nf; ++i) c[i] = self->g_[i] - kSlackScale * x[nz + i / kFovPerNode];
  for (int j = 0; j < nz; ++j) {
    c[nf + j] = self->delta_[j] - self->ub_[j];
    c[nf + nz + j] = self->lb_[j] - self->delta_[j];
  }
  bool finite = true;
  for (unsigned i = 0; i < m; ++i) {
    if (!std::isfinite(c[i])) {
      c[i] = kBadConstraint;
      finite = false;
    }
  }
  if (!grad) return;
  Eigen::Map<RowMajorMatrix> G(grad, m, n);
  G.setZero();
  for (int i = 0; i < nf; ++i) {
    self->sumOverBlocks(self->jac_.row(i).data(), self->jb_.data());  // Bᵀ Jᵢᵀ
    G.row(i).head(nz) = (self->T_.transpose() * self->jb_).transpose();
    G(i, nz + i / kFovPerNode) = -kSlackScale;
  }
  G.block(nf, 0, nz, nz) = self->T_;
  G.block(nf + nz, 0, nz, nz) = -self->T_;
  if (!finite || !G.allFinite()) G.setZero();
}

SolveResult PenaltyOcpSolver::solve(OcpProblem& problem, Eigen::VectorXd& U,
                                    bool /*warm_started*/) {
  SolveResult res;
  problem_ = &problem;
  const Input& lo = problem.inputLower();
  const Input& hi = problem.inputUpper();
  u0_ = U;
  for (int j = 0; j < nv_; ++j) u0_[j] = std::clamp(u0_[j], lo[j % kNu], hi[j % kNu]);
  if (!u0_.allFinite()) {
    res.status = SolveStatus::kFailedShifted;
    res.message = "penalty solve: non-finite start";
    problem_ = nullptr;
    return res;
  }
  // Preconditioner: Bᵀ H B + Levenberg term at U_0, T = L⁻ᵀ.
  problem.gaussNewtonHessian(u0_.data(), &H_);
  Hz_.setZero(nz_, nz_);
  for (int a = 0; a < numBlocks(); ++a) {
    for (int b = 0; b < numBlocks(); ++b) {
      for (int ka = block_start_[a]; ka < block_start_[a + 1]; ++ka) {
        for (int kb = block_start_[b]; kb < block_start_[b + 1]; ++kb) {
          Hz_.block<kNu, kNu>(kNu * a, kNu * b) += H_.block<kNu, kNu>(kNu * ka, kNu * kb);
        }
      }
    }
  }
  const double lev = std::max(params_.levenberg * Hz_.trace() / nz_, 1e-9);
  Hz_.diagonal().array() += lev;
  const Eigen::LLT<Eigen::MatrixXd> llt(Hz_);
  if (llt.info() != Eigen::Success || !Hz_.allFinite()) {
    T_ = Eigen::MatrixXd::Identity(nz_, nz_);
  } else {
    T_ = llt.matrixU().solve(Eigen::MatrixXd::Identity(nz_, nz_));  // Lᵀ⁻¹
  }
  // Bound rows: each block variable within the tightest of its intervals' ranges around U_0.
  for (int j = 0; j < nz_; ++j) {
    const int b = j / kNu, i = j % kNu;
    ub_[j] = HUGE_VAL;
    lb_[j] = -HUGE_VAL;
    for (int k = block_start_[b]; k < block_start_[b + 1]; ++k) {
      ub_[j] = std::min(ub_[j], hi[i] - u0_[kNu * k + i]);
      lb_[j] = std::max(lb_[j], lo[i] - u0_[kNu * k + i]);
    }
  }
  // Start: no change, slacks at each node's violation (feasible).
  problem.fovConstraints(u0_.data(), g_.data(), nullptr);
  for (int j = 0; j < nz_; ++j) x_[j] = 0.0;
  for (int k = 0; k < n_; ++k) {
    double worst = 0.0;
    for (int i = 0; i < kFovPerNode; ++i) {
      const double v = g_[kFovPerNode * k + i];
      worst = std::isfinite(v) ? std::max(worst, v) : kMaxSlack;
    }
    x_[nz_ + k] = std::min(worst, kMaxSlack) / kSlackScale;
    lo_[nz_ + k] = 0.0;
    hi_[nz_ + k] = kMaxSlack / kSlackScale;
  }
  opt_->set_lower_bounds(lo_);
  opt_->set_upper_bounds(hi_);
  nlopt::result r = nlopt::FAILURE;
  double f = 0.0;
  try {
    r = opt_->optimize(x_, f);
  } catch (const nlopt::roundoff_limited&) {
    r = nlopt::ROUNDOFF_LIMITED;  // x_ holds the last iterate
  } catch (const std::exception& e) {
    r = nlopt::FAILURE;
    res.message = e.what();
  }
  res.evaluations = opt_->get_numevals();
  res.nlopt_code = static_cast<int>(r);
  if (r == nlopt::MAXEVAL_REACHED || r == nlopt::MAXTIME_REACHED) {
    res.status = SolveStatus::kMaxEval;
  } else if (r > 0) {
    res.status = SolveStatus::kOk;
  } else {
    res.status = SolveStatus::kRoundoff;  // keep the last iterate; judged below
  }
  toInputs(x_.data());
  for (int j = 0; j < nv_; ++j) u_[j] = std::clamp(u_[j], lo[j % kNu], hi[j % kNu]);
  res.cost = problem.cost(u_.data(), nullptr);
  if (!u_.allFinite() || !std::isfinite(res.cost) || res.cost >= kBadCost) {
    res.status = SolveStatus::kFailedShifted;
    if (res.message.empty()) res.message = "penalty solve: non-finite solution";
  } else {
    U = u_;
  }
  problem_ = nullptr;
  return res;
}

}  // namespace pcvpc::controller
