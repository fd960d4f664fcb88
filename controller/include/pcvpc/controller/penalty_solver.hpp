#pragma once
/// @file
/// The controller's fallback when the hard-FOV NLP has no solution from the current state (the
/// tag already at the image edge, a reference the vehicle cannot follow) or SLSQP fails: the same
/// OCP with the FOV constraint as an exact L1 penalty,
///
///     min_{U, t}  J(U) + ρ Σ_k t_k   s.t.  g_{k,i}(U) ≤ t_k,  t_k ≥ 0,  u_min ≤ u_k ≤ u_max,
///
/// one slack per node over its five FOV rows (so ρ Σ_k max(0, max_i g_{k,i}) is the penalty: an
/// ℓ1-over-nodes of ℓ∞-over-rows norm of the violation, exact — the constrained optimum whenever
/// one exists — once ρ exceeds the dual norm of the constraint's multipliers). The slack form is
/// smooth and always feasible (t_k = the node's violation), so SLSQP always has a starting point;
/// the plan it returns is the best it found from the current state, which the shifted previous
/// plan, solved from an older state, is not.
///
/// Parametrised as the hard solver is (ocp_solver.hpp): move blocks (U = U_0 + B δ) and the
/// Gauss–Newton preconditioner (δ = L⁻ᵀ z, L Lᵀ = Bᵀ H B + Levenberg term at U_0), so SLSQP's first
/// step is a Gauss–Newton step; the input bounds are linear rows in z. Slacks are in units of
/// kSlackScale bearing units.

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "pcvpc/controller/ocp_solver.hpp"

namespace pcvpc::controller {

class PenaltyOcpSolver : public OcpSolver {
 public:
  PenaltyOcpSolver(const SolverParams& params, int num_variables, int horizon);
  ~PenaltyOcpSolver() override;
  std::string name() const override { return "l1_penalty_slsqp"; }
  /// Returns kOk, kMaxEval or kRoundoff with the best iterate for any finite start (kFailedShifted
  /// only when nothing finite came out). `warm_started` is ignored: every run hands every row.
  SolveResult solve(OcpProblem& problem, Eigen::VectorXd& U, bool warm_started) override;

  static constexpr double kSlackScale = 0.01;

 private:
  using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  static double objectiveThunk(unsigned n, const double* x, double* grad, void* data);
  static void constraintThunk(unsigned m, double* c, unsigned n, const double* x, double* grad,
                              void* data);
  int numBlocks() const { return static_cast<int>(block_start_.size()) - 1; }
  void toInputs(const double* x);  // u_ = u0_ + B T z
  // Bᵀ v for a per-interval vector (kNu values per interval) into per-block values.
  void sumOverBlocks(const double* per_interval, double* per_block) const;

  SolverParams params_;
  int nv_, n_, nz_;               // inputs 4N, nodes N, block variables
  std::vector<int> block_start_;  // first interval of each block, then N
  std::unique_ptr<nlopt::opt> opt_;
  OcpProblem* problem_ = nullptr;  // valid during solve()
  Eigen::VectorXd u0_, u_, delta_, grad_u_, g_, ub_, lb_;
  Eigen::MatrixXd H_, Hz_, T_;  // T = L⁻ᵀ
  RowMajorMatrix jac_;          // FOV Jacobian in U (5N × 4N)
  Eigen::MatrixXd jb_;          // one FOV row's Bᵀ Jᵀ (per-block)
  std::vector<double> x_, lo_, hi_, tol_;
};

}  // namespace pcvpc::controller
