#include "pcvpc/controller/ocp_solver.hpp"

#include <nlopt.hpp>

#include "pcvpc/controller/rti_solver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pcvpc::controller {
namespace {

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Value returned for a non-finite objective or constraint: makes the solver's line search back off.
constexpr double kBadCost = 1e30;
constexpr double kBadConstraint = 1e3;

SolveStatus statusOf(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS:
    case nlopt::STOPVAL_REACHED:
    case nlopt::FTOL_REACHED:
    case nlopt::XTOL_REACHED:
      return SolveStatus::kOk;
    case nlopt::MAXEVAL_REACHED:
    case nlopt::MAXTIME_REACHED:
      return SolveStatus::kMaxEval;
    case nlopt::ROUNDOFF_LIMITED:
      return SolveStatus::kRoundoff;
    default:
      return SolveStatus::kFailedShifted;
  }
}

}  // namespace

MoveBlocks::MoveBlocks(const std::vector<int>& lengths, int horizon) {
  start_.push_back(0);
  if (lengths.empty()) {
    for (int k = 1; k <= horizon; ++k) start_.push_back(k);
    return;
  }
  for (int len : lengths) {
    if (len < 1) throw std::invalid_argument("move_blocks: block lengths must be positive");
    start_.push_back(start_.back() + len);
  }
  if (start_.back() != horizon) {
    throw std::invalid_argument("move_blocks: block lengths sum to " +
                                std::to_string(start_.back()) + ", the horizon is " +
                                std::to_string(horizon));
  }
}

void MoveBlocks::expandWith(const std::vector<int>& start, const Eigen::VectorXd& u0,
                            const Eigen::VectorXd& delta, Eigen::VectorXd* u) {
  for (std::size_t b = 0; b + 1 < start.size(); ++b) {
    for (int k = start[b]; k < start[b + 1]; ++k) {
      u->segment<kNu>(kNu * k) =
          u0.segment<kNu>(kNu * k) + delta.segment<kNu>(kNu * static_cast<int>(b));
    }
  }
}

void MoveBlocks::sumWith(const std::vector<int>& start, const double* per_interval,
                         double* per_block) {
  for (std::size_t b = 0; b + 1 < start.size(); ++b) {
    Eigen::Map<Eigen::Matrix<double, kNu, 1>> out(per_block + kNu * b);
    out.setZero();
    for (int k = start[b]; k < start[b + 1]; ++k) {
      out += Eigen::Map<const Eigen::Matrix<double, kNu, 1>>(per_interval + kNu * k);
    }
  }
}

void MoveBlocks::expand(const Eigen::VectorXd& u0, const Eigen::VectorXd& delta,
                        Eigen::VectorXd* u) const {
  expandWith(start_, u0, delta, u);
}

void MoveBlocks::sumOverBlocks(const double* per_interval, double* per_block) const {
  sumWith(start_, per_interval, per_block);
}

bool SolveResult::usable() const {
  return status == SolveStatus::kOk || status == SolveStatus::kMaxEval ||
         status == SolveStatus::kRoundoff;
}

NloptOcpSolver::Algorithm NloptOcpSolver::parseAlgorithm(const std::string& name) {
  if (name == "slsqp") return Algorithm::kSlsqp;
  if (name == "ccsaq") return Algorithm::kCcsaq;
  if (name == "mma") return Algorithm::kMma;
  if (name == "auglag_slsqp") return Algorithm::kAuglagSlsqp;
  if (name == "auglag_lbfgs") return Algorithm::kAuglagLbfgs;
  throw std::invalid_argument("unknown NLopt algorithm '" + name + "'");
}

NloptOcpSolver::NloptOcpSolver(Algorithm algorithm, const SolverParams& params, int num_variables,
                               int num_fov_constraints)
    : algorithm_(algorithm),
      params_(params),
      precondition_(params.preconditioner == "gauss_newton"),
      nv_(num_variables),
      nfov_(num_fov_constraints) {
  const int horizon = nv_ / kNu;
  block_start_ = MoveBlocks(params_.move_blocks, horizon).starts();
  nz_ = kNu * (static_cast<int>(block_start_.size()) - 1);
  const unsigned n = static_cast<unsigned>(nz_);
  switch (algorithm_) {
    case Algorithm::kSlsqp:
      opt_ = std::make_unique<nlopt::opt>(nlopt::LD_SLSQP, n);
      break;
    case Algorithm::kCcsaq:
    case Algorithm::kMma:
      opt_ = std::make_unique<nlopt::opt>(
          algorithm_ == Algorithm::kCcsaq ? nlopt::LD_CCSAQ : nlopt::LD_MMA, n);
      opt_->set_param("dual_maxeval", params_.ccsa_dual_maxeval);
      if (params_.ccsa_inner_maxeval > 0)
        opt_->set_param("inner_maxeval", params_.ccsa_inner_maxeval);
      break;
    case Algorithm::kAuglagSlsqp:
    case Algorithm::kAuglagLbfgs:
      opt_ = std::make_unique<nlopt::opt>(nlopt::AUGLAG, n);
      local_ = std::make_unique<nlopt::opt>(
          algorithm_ == Algorithm::kAuglagSlsqp ? nlopt::LD_SLSQP : nlopt::LD_LBFGS, n);
      local_->set_ftol_rel(params_.ftol_rel);
      local_->set_xtol_abs(params_.xtol_abs);
      local_->set_maxeval(params_.inner_maxeval);
      opt_->set_local_optimizer(*local_);
      break;
  }
  opt_->set_min_objective(&NloptOcpSolver::objectiveThunk, this);
  opt_->set_maxtime(params_.maxtime_s);
  opt_->set_ftol_rel(params_.ftol_rel);
  opt_->set_xtol_abs(params_.xtol_abs);

  u_ws_.setZero(nv_);
  u_.setZero(nv_);
  delta_.setZero(nz_);
  grad_u_.setZero(nv_);
  lo_.setZero(nv_);
  hi_.setZero(nv_);
  g_all_.setZero(nfov_);
  hessian_.setZero(nv_, nv_);
  hessian_b_.setZero(nv_, nz_);
  hessian_z_.setZero(nz_, nz_);
  llt_ = Eigen::LLT<Eigen::MatrixXd>(nz_);
  llt_.compute(Eigen::MatrixXd::Identity(nz_, nz_));
  jac_u_.setZero(nfov_, nv_);
  jac_sel_t_.setZero(nz_, nfov_);
  bound_rows_.setZero(2 * nz_, nz_);
  z_.assign(n, 0.0);
  zlo_.assign(n, -HUGE_VAL);
  zhi_.assign(n, HUGE_VAL);
  const auto total = static_cast<std::size_t>(nfov_ + 2 * nz_);
  tol_.reserve(total);
  fov_sel_.reserve(static_cast<std::size_t>(nfov_));
  upper_sel_.reserve(n);
  lower_sel_.reserve(n);
  fov_in_.assign(static_cast<std::size_t>(nfov_), 0);
  upper_in_.assign(n, 0);
  lower_in_.assign(n, 0);
}

NloptOcpSolver::~NloptOcpSolver() = default;

std::string NloptOcpSolver::name() const {
  switch (algorithm_) {
    case Algorithm::kSlsqp:
      return "slsqp";
    case Algorithm::kCcsaq:
      return "ccsaq";
    case Algorithm::kMma:
      return "mma";
    case Algorithm::kAuglagSlsqp:
      return "auglag_slsqp";
    case Algorithm::kAuglagLbfgs:
      return "auglag_lbfgs";
  }
  return "?";
}

int NloptOcpSolver::numBlocks() const { return static_cast<int>(block_start_.size()) - 1; }

void NloptOcpSolver::toInputs(const double* z) {
  const Eigen::Map<const Eigen::VectorXd> zm(z, nz_);
  delta_ = zm;
  if (precondition_) llt_.matrixU().solveInPlace(delta_);  // L⁻ᵀ z
  MoveBlocks::expandWith(block_start_, u_ws_, delta_, &u_);
}

void NloptOcpSolver::sumOverBlocks(const double* per_interval, double* per_block) const {
  MoveBlocks::sumWith(block_start_, per_interval, per_block);
}

double NloptOcpSolver::boundExcess(int jz, bool upper, const Eigen::VectorXd& u) const {
  const int b = jz / kNu;
  const int i = jz % kNu;
  double excess = -HUGE_VAL;
  for (int k = block_start_[b]; k < block_start_[b + 1]; ++k) {
    const int j = kNu * k + i;
    excess = std::max(excess, upper ? u[j] - hi_[j] : lo_[j] - u[j]);
  }
  return excess;
}

double NloptOcpSolver::objectiveThunk(unsigned n, const double* z, double* grad, void* data) {
  auto* self = static_cast<NloptOcpSolver*>(data);
  self->toInputs(z);
  const double J = self->problem_->cost(self->u_.data(), grad ? self->grad_u_.data() : nullptr);
  if (!std::isfinite(J) || (grad && !self->grad_u_.allFinite())) {
    if (grad) Eigen::Map<Eigen::VectorXd>(grad, n).setZero();
    return kBadCost;
  }
  if (grad) {
    Eigen::Map<Eigen::VectorXd> g(grad, n);
    self->sumOverBlocks(self->grad_u_.data(), grad);                // Bᵀ ∇_U J
    if (self->precondition_) self->llt_.matrixL().solveInPlace(g);  // Tᵀ Bᵀ ∇_U J = L⁻¹ Bᵀ ∇_U J
  }
  return J;
}

void NloptOcpSolver::constraintThunk(unsigned m, double* c, unsigned n, const double* z,
                                     double* grad, void* data) {
  auto* self = static_cast<NloptOcpSolver*>(data);
  const int mf = static_cast<int>(self->fov_sel_.size());
  self->toInputs(z);
  self->problem_->fovConstraints(self->u_.data(), self->g_all_.data(),
                                 grad && mf > 0 ? self->jac_u_.data() : nullptr, self->last_node_);
  int row = 0;
  for (int i : self->fov_sel_) c[row++] = self->g_all_[i];
  for (int j : self->upper_sel_) c[row++] = self->boundExcess(j, true, self->u_);
  for (int j : self->lower_sel_) c[row++] = self->boundExcess(j, false, self->u_);
  bool finite = Eigen::Map<Eigen::VectorXd>(c, m).allFinite();
  if (grad) {
    Eigen::Map<RowMajorMatrix> G(grad, m, n);
    if (mf > 0) {
      auto sel = self->jac_sel_t_.leftCols(mf);
      for (int i = 0; i < mf; ++i) {
        self->sumOverBlocks(self->jac_u_.row(self->fov_sel_[static_cast<std::size_t>(i)]).data(),
                            sel.col(i).data());  // Bᵀ Jᵀ
      }
      // Rows of J B T = J B L⁻ᵀ, i.e. (L⁻¹ Bᵀ Jᵀ)ᵀ.
      if (self->precondition_) self->llt_.matrixL().solveInPlace(sel);
      G.topRows(mf) = sel.transpose();
    }
    const int mb = static_cast<int>(m) - mf;
    if (mb > 0) G.bottomRows(mb) = self->bound_rows_.topRows(mb);
    finite = finite && G.allFinite();
    if (!finite) G.setZero();
  }
  if (!finite) {
    for (unsigned i = 0; i < m; ++i) {
      if (!std::isfinite(c[i])) c[i] = kBadConstraint;
    }
  }
}

void NloptOcpSolver::selectRows(bool screen) {
  fov_sel_.clear();
  upper_sel_.clear();
  lower_sel_.clear();
  std::fill(fov_in_.begin(), fov_in_.end(), 0);
  std::fill(upper_in_.begin(), upper_in_.end(), 0);
  std::fill(lower_in_.begin(), lower_in_.end(), 0);
  problem_->fovConstraints(u_ws_.data(), g_all_.data(), nullptr);
  const double margin = screen ? params_.screen_fov_margin : -1.0;
  for (int i = 0; i < nfov_; ++i) {
    if (margin < 0.0 || !(g_all_[i] <= -margin)) {
      fov_sel_.push_back(i);
      fov_in_[static_cast<std::size_t>(i)] = 1;
    }
  }
  if (!precondition_) return;  // native box bounds
  const double frac = screen ? params_.screen_bound_fraction : -1.0;
  for (int j = 0; j < nz_; ++j) {
    // A block's row is handed when one of its intervals is near the bound. The input range is the
    // same at every interval.
    const int j0 = kNu * block_start_[j / kNu] + j % kNu;
    const double band = frac * (hi_[j0] - lo_[j0]);
    if (frac < 0.0 || boundExcess(j, true, u_ws_) > -band) {
      upper_sel_.push_back(j);
      upper_in_[static_cast<std::size_t>(j)] = 1;
    }
    if (frac < 0.0 || boundExcess(j, false, u_ws_) > -band) {
      lower_sel_.push_back(j);
      lower_in_[static_cast<std::size_t>(j)] = 1;
    }
  }
}

bool NloptOcpSolver::addViolatedRows() {
  bool added = false;
  problem_->fovConstraints(u_.data(), g_all_.data(), nullptr);
  for (int i = 0; i < nfov_; ++i) {
    const auto is = static_cast<std::size_t>(i);
    // Rows that are violated, or nearly so, join (a margin keeps the next run from stopping on
    // the boundary of a row it cannot see).
    if (!fov_in_[is] && !(g_all_[i] <= -0.1 * std::max(params_.screen_fov_margin, 0.0))) {
      fov_sel_.push_back(i);
      fov_in_[is] = 1;
      added = true;
    }
  }
  std::sort(fov_sel_.begin(), fov_sel_.end());
  if (!precondition_) return added;
  for (int j = 0; j < nz_; ++j) {
    const auto js = static_cast<std::size_t>(j);
    if (!upper_in_[js] && boundExcess(j, true, u_) > -1e-9) {
      upper_sel_.push_back(j);
      upper_in_[js] = 1;
      added = true;
    }
    if (!lower_in_[js] && boundExcess(j, false, u_) > -1e-9) {
      lower_sel_.push_back(j);
      lower_in_[js] = 1;
      added = true;
    }
  }
  return added;
}

void NloptOcpSolver::installConstraint() {
  opt_->remove_inequality_constraints();
  last_node_ = fov_sel_.empty() ? 0 : fov_sel_.back() / kFovPerNode + 1;
  // Bound rows of block variable j: ∂δ_j/∂z = row j of T = L⁻ᵀ = (L⁻¹ e_j)ᵀ; constant during a
  // solve.
  int row = 0;
  for (int pass = 0; pass < 2; ++pass) {
    for (int j : pass == 0 ? upper_sel_ : lower_sel_) {
      auto e = bound_rows_.row(row++).transpose();
      e.setZero();
      e[j] = pass == 0 ? 1.0 : -1.0;
      if (precondition_) llt_.matrixL().solveInPlace(e);
    }
  }
  const std::size_t mf = fov_sel_.size();
  const std::size_t m = mf + upper_sel_.size() + lower_sel_.size();
  last_rows_ = static_cast<int>(m);
  if (m == 0) return;
  tol_.assign(m, 1e-9);
  std::fill(tol_.begin(), tol_.begin() + static_cast<std::ptrdiff_t>(mf), params_.fov_tolerance);
  opt_->add_inequality_mconstraint(&NloptOcpSolver::constraintThunk, this, tol_);
}

SolveResult NloptOcpSolver::solve(OcpProblem& problem, Eigen::VectorXd& U, bool warm_started) {
  SolveResult res = solveOnce(problem, U, warm_started);
  if (res.usable() && U.allFinite() &&
      !(problem.maxFovViolation(U.data()) <= params_.fov_tolerance)) {
    // SLSQP can stop on the objective tolerance with the FOV constraint still violated by a
    // little (seen near the image edge right after a start); one more warm run from that iterate
    // restores feasibility. Kept only when it is usable.
    u_retry_ = U;
    const SolveResult again = solveOnce(problem, u_retry_, true);
    if (again.usable() && u_retry_.allFinite()) {
      U = u_retry_;
      const int evaluations = res.evaluations + again.evaluations;
      res = again;
      res.evaluations = evaluations;
    }
  }
  return res;
}

SolveResult NloptOcpSolver::solveOnce(OcpProblem& problem, Eigen::VectorXd& U, bool warm_started) {
  SolveResult res;
  if (problem.numVariables() != nv_ || problem.numFovConstraints() != nfov_ || U.size() != nv_) {
    res.status = SolveStatus::kFailedShifted;
    res.message = "dimension mismatch";
    return res;
  }
  if (!U.allFinite() || !problem.initialState().allFinite()) {
    res.status = SolveStatus::kFailedShifted;
    res.nlopt_code = nlopt::FAILURE;
    res.message = "non-finite initial state or warm start";
    return res;
  }
  problem_ = &problem;
  const int N = nv_ / kNu;
  for (int k = 0; k < N; ++k) {
    lo_.segment<kNu>(kNu * k) = problem.inputLower();
    hi_.segment<kNu>(kNu * k) = problem.inputUpper();
  }
  u_ws_ = U.cwiseMax(lo_).cwiseMin(hi_);
  std::fill(z_.begin(), z_.end(), 0.0);

  if (precondition_) {
    problem.gaussNewtonHessian(u_ws_.data(), &hessian_);
    // Bᵀ H B: H's columns summed over each block (H B), then its rows (H is symmetric, so the
    // rows of H B are summed as the columns of (H B)ᵀ = Bᵀ H).
    for (int j = 0; j < nz_; ++j) {
      const int b = j / kNu;
      const int i = j % kNu;
      auto col = hessian_b_.col(j);
      col.setZero();
      for (int k = block_start_[b]; k < block_start_[b + 1]; ++k) col += hessian_.col(kNu * k + i);
    }
    for (int j = 0; j < nz_; ++j) sumOverBlocks(hessian_b_.col(j).data(), hessian_z_.col(j).data());
    const double mu = params_.levenberg * hessian_z_.trace() / nz_ + 1e-12;
    hessian_z_.diagonal().array() += mu;
    llt_.compute(hessian_z_);
    if (llt_.info() != Eigen::Success || !hessian_z_.allFinite()) {
      // Jacobi fallback; identity when even the diagonal is unusable.
      const Eigen::VectorXd diag = hessian_z_.diagonal();
      hessian_z_.setIdentity();
      if (diag.allFinite()) hessian_z_.diagonal() = diag.cwiseMax(1e-12);
      llt_.compute(hessian_z_);
    }
    std::fill(zlo_.begin(), zlo_.end(), -HUGE_VAL);
    std::fill(zhi_.begin(), zhi_.end(), HUGE_VAL);
  } else {
    // δ_j may move every interval of its block only as far as the tightest allows.
    for (int j = 0; j < nz_; ++j) {
      zlo_[static_cast<std::size_t>(j)] = boundExcess(j, false, u_ws_);
      zhi_[static_cast<std::size_t>(j)] = -boundExcess(j, true, u_ws_);
    }
  }
  opt_->set_lower_bounds(zlo_);
  opt_->set_upper_bounds(zhi_);
  opt_->set_maxeval(warm_started ? params_.maxeval : params_.cold_maxeval);
  selectRows(warm_started);

  nlopt::result r = nlopt::FAILURE;
  last_rounds_ = 0;
  for (int round = 0; round < params_.screen_max_rounds; ++round) {
    installConstraint();
    ++last_rounds_;
    double f = 0.0;
    try {
      r = opt_->optimize(z_, f);
    } catch (const nlopt::roundoff_limited&) {
      r = nlopt::ROUNDOFF_LIMITED;  // z_ holds the last (best) iterate
    } catch (const nlopt::forced_stop&) {
      r = nlopt::FORCED_STOP;
      res.message = "forced stop";
    } catch (const std::exception& e) {
      r = nlopt::FAILURE;
      res.message = e.what();
    }
    res.evaluations += opt_->get_numevals();
    if (statusOf(r) == SolveStatus::kFailedShifted) break;
    toInputs(z_.data());
    if (!u_.allFinite() || !addViolatedRows()) break;
    // Rows it could not see were violated: the iterate may lie far outside the feasible set, where
    // the problem is strongly nonlinear, so the next run restarts from the warm start, and the
    // last allowed run sees every row.
    if (round + 1 < params_.screen_max_rounds) {
      std::fill(z_.begin(), z_.end(), 0.0);
      if (round + 2 == params_.screen_max_rounds) selectRows(false);
    }
  }
  res.nlopt_code = static_cast<int>(r);
  res.status = statusOf(r);
  toInputs(z_.data());
  U = u_.cwiseMax(lo_).cwiseMin(hi_);
  res.cost = problem.cost(U.data(), nullptr);
  if (!U.allFinite() || !std::isfinite(res.cost) || res.cost >= kBadCost) {
    res.status = SolveStatus::kFailedShifted;
    if (res.message.empty()) res.message = "non-finite solution";
  } else if (!res.usable() && res.message.empty()) {
    res.message = "nlopt result " + std::to_string(res.nlopt_code);
  }
  problem_ = nullptr;
  return res;
}

std::unique_ptr<OcpSolver> makeSolver(const SolverParams& params, const OcpProblem& problem) {
  if (params.algorithm == "rti") {
    return std::make_unique<RtiOcpSolver>(params, problem.numVariables(),
                                          problem.numFovConstraints());
  }
  return std::make_unique<NloptOcpSolver>(NloptOcpSolver::parseAlgorithm(params.algorithm), params,
                                          problem.numVariables(), problem.numFovConstraints());
}

}  // namespace pcvpc::controller
