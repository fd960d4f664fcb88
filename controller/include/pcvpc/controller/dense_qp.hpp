#pragma once
/// @file
/// A compact dense convex QP solver for the real-time-iteration feedback (rti_solver.hpp):
///
///     min_x  ½ xᵀ H x + fᵀ x   s.t.   A x ≤ b,      H symmetric positive definite (n × n).
///
/// Goldfarb–Idnani dual active set method (Goldfarb & Idnani, Math. Programming 27, 1983): start
/// at the unconstrained minimiser −H⁻¹ f, add the most violated row, take the dual step that keeps
/// the multipliers non-negative (dropping a row whose multiplier reaches zero), repeat until no
/// row is violated. It works on J = L⁻ᵀ Q and the triangular R of the active rows' normals
/// (Jᵀ N_A = [R; 0]), updated by Givens rotations, so the Cholesky factor L of H is computed once
/// per Hessian (setHessian) and reused by every solve with that Hessian. Inactive rows cost one
/// dot product per iteration, so rows far from activity need no screening: every FOV and bound
/// row of the horizon is handed in.
///
/// Infeasible problems (rows that cannot all hold) are reported (QpStatus::kInfeasible), never a
/// crash or a non-finite x; non-finite data give QpStatus::kInvalidInput and leave x unchanged.
/// No heap allocation after construction for problems within its sizes (the per-row workspace
/// grows once, to the largest row count seen).

#include <Eigen/Core>

namespace pcvpc::controller {

enum class QpStatus {
  kOptimal,        ///< KKT point found: x is the minimiser
  kInfeasible,     ///< the rows have no common point (the dual is unbounded)
  kMaxIterations,  ///< iteration cap reached (cycling on degenerate data): x is primal-infeasible
  kInvalidInput,   ///< non-finite or mismatched data, or H not positive definite
};

const char* toString(QpStatus status);

struct QpResult {
  QpStatus status = QpStatus::kInvalidInput;
  int iterations = 0;    ///< rows added plus rows dropped
  int active = 0;        ///< active rows at the end
  double objective = 0;  ///< ½ xᵀ H x + fᵀ x at x (kOptimal only)
};

class DenseQp {
 public:
  /// Workspace for up to `max_variables` variables.
  explicit DenseQp(int max_variables);

  /// Factorises H (the symmetric lower triangle is read). false when it is not positive definite
  /// or not finite; solve() then returns kInvalidInput until a usable Hessian is set.
  bool setHessian(const Eigen::MatrixXd& H);
  int numVariables() const { return n_; }
  /// The lower Cholesky factor L of the current Hessian (H = L Lᵀ).
  const Eigen::MatrixXd& choleskyFactor() const { return L_; }

  /// Solves with the current Hessian. A: m × n (row i is a_iᵀ), b: m values (+∞ allowed: a row
  /// that never binds). x: the minimiser on kOptimal; lambda (optional): the m multipliers
  /// (λ ≥ 0, λ_i > 0 only on active rows), so H x + f + Aᵀ λ = 0.
  /// `feasibility_tol`: a row counts as violated above b_i + feasibility_tol.
  QpResult solve(const Eigen::VectorXd& f, const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                 Eigen::VectorXd* x, Eigen::VectorXd* lambda = nullptr,
                 double feasibility_tol = 1e-9);

 private:
  bool addConstraint(int q);            // Givens update of J, R with d_; false: row dependent
  void dropConstraint(int pos, int q);  // removes active position pos (q active before)

  int n_ = 0;
  int max_n_;
  bool factor_ok_ = false;
  Eigen::MatrixXd H_, L_, J0_;  // J0 = L⁻ᵀ
  Eigen::MatrixXd J_, R_;
  Eigen::VectorXd d_, z_, r_, u_, x_, np_;
  Eigen::VectorXd slack_, row_scale_;  // per row: b − A x, max(1, ‖a_i‖)
  Eigen::VectorXi active_;
  double r_norm_ = 1.0;
};

}  // namespace pcvpc::controller
