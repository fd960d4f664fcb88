#pragma once
/// @file
/// Real-time iteration (RTI) on the single-shooting OCP (`solver.algorithm: rti`): one
/// Gauss–Newton SQP step per estimate, split into a *preparation* that needs only the predicted
/// initial state and a *feedback* that needs the estimate (Diehl's RTI scheme, as ACADO runs it).
///
/// Preparation, along the warm start Ū (the shifted previous plan) from the predicted parameters
/// p̄ = [x̄_0, ω̄_0] (the state and body rate the previous plan predicts at the next plan start):
/// rollout with sensitivities, cost gradient g (adjoint), Gauss–Newton Hessian H, the FOV values
/// and Jacobians ∂g/∂U, and the derivatives w.r.t. p (OcpProblem::parameterSensitivities), all in
/// the move-blocked correction δ (U = Ū + B δ); Bᵀ H B + Levenberg term is factorised once.
///
/// Feedback, with δp = p − p̄ from the estimate:
///
///   min_δ  ½ δᵀ H_δ δ + (g_δ + H_δp δp)ᵀ δ
///   s.t.   g_fov + A_δ δ + A_p δp ≤ 0          (every FOV row at nodes 1..N, linearised)
///          u_min − Ū ≤ δ_b ≤ u_max − Ū         (the tightest interval of each block)
///
/// solved by the dense Goldfarb–Idnani QP on the prefactored Hessian (dense_qp.hpp), i.e. one
/// parametric Gauss–Newton QP as in ACADO's feedback step; the dependence on δp is the
/// Gauss–Newton one (first order in δp for the constraints, the Gauss–Newton cross term for the
/// gradient). Its plan is rolled out on the nonlinear model; when that violates a FOV row by more
/// than fov_tolerance, up to rti_max_corrections feasibility projections follow: the smallest
/// change of the plan, in units of each input's range, that meets the FOV rows re-linearised at
/// the plan (one forward-sensitivity sweep and a QP with a diagonal Hessian each, no new
/// preparation); the violation left is second order in the one before. A QP
/// without solution (infeasible, iteration cap, non-finite data) is a failed solve: the caller
/// falls back as for SLSQP. The step is taken in full unless it raises the exact-penalty merit J +
/// ρ Σ_k max(0, max_i g_k,i) (ρ = fov_penalty_weight) above the warm start's; then it is halved (at
/// most three times, else the warm start is kept): a full Gauss–Newton step is not a descent step
/// where the residuals are large.
///
/// Cold starts (from hover, far from any optimum) are not what one Gauss–Newton step is for: they
/// run the SLSQP solver (NloptOcpSolver, cold_maxeval) instead.

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "pcvpc/controller/dense_qp.hpp"
#include "pcvpc/controller/ocp_solver.hpp"

namespace pcvpc::controller {

/// What the last feedback did (diagnostics, the benchmark).
struct RtiStats {
  int qp_iterations = 0;  ///< Goldfarb–Idnani iterations, summed over the QPs of the solve
  int active_rows = 0;    ///< active rows of the last QP
  int qps = 0;            ///< QPs solved (1 + second-order corrections)
  int corrections = 0;    ///< feasibility projections after the step
  double step = 1.0;      ///< step length of the last QP's step (0: the warm start kept)
};

class RtiOcpSolver : public OcpSolver {
 public:
  RtiOcpSolver(const SolverParams& params, int num_variables, int num_fov_constraints);
  ~RtiOcpSolver() override;

  std::string name() const override { return "rti"; }
  bool supportsPreparation() const override { return true; }
  /// Linearises the problem as currently set (x_0, ω_0, reference: the predicted ones) around
  /// U_warm (clamped to the bounds) and factorises the QP. false when a derivative is non-finite
  /// or the Hessian cannot be factorised (nothing prepared).
  bool prepare(OcpProblem& problem, const Eigen::VectorXd& U_warm) override;
  bool prepared() const override { return prepared_; }
  void invalidatePreparation() override { prepared_ = false; }
  /// One Gauss–Newton QP from the preparation with δp = p − p̄ taken from problem's x_0 and ω_0
  /// (same reference), then corrections; writes the plan into U (4N values).
  SolveResult feedback(OcpProblem& problem, Eigen::VectorXd& U) override;
  /// Warm: prepare at the problem's current x_0 around U, then feedback. Cold: SLSQP.
  SolveResult solve(OcpProblem& problem, Eigen::VectorXd& U, bool warm_started) override;

  const RtiStats& lastStats() const { return stats_; }

 private:
  SolveResult feedbackOnce(OcpProblem& problem, Eigen::VectorXd& U);
  // The QP re-solved with the FOV rows' linearisation error at U = Ū + B δ_ moved into their
  // bounds; the result in delta_soc_ and u_trial_. false when that QP has no solution.
  bool secondOrderCorrection(OcpProblem& problem, const Eigen::VectorXd& U);
  // The smallest change (input-range metric) of U = Ū + B δ_c that meets the FOV rows
  // re-linearised at U; the result in delta_soc_ and u_trial_. false when nothing is over
  // fov_tolerance or that QP has no solution.
  bool feasibilityProjection(OcpProblem& problem, const Eigen::VectorXd& U,
                             const Eigen::VectorXd& delta_c);
  // J + ρ θ, θ = Σ_k max(0, max_i g_k,i) (written to *violation).
  double merit(OcpProblem& problem, const Eigen::VectorXd& U, double* violation);

  SolverParams params_;
  int nv_, nfov_, nz_;
  std::vector<int> block_start_;
  std::unique_ptr<NloptOcpSolver> cold_;  // SLSQP for cold starts
  DenseQp qp_;
  DenseQp proj_qp_;  // the projection's QP: its diagonal metric, factorised once
  bool proj_ready_ = false;
  Eigen::VectorXd proj_metric_, proj_f_;
  bool prepared_ = false;
  RtiStats stats_;
  // Preparation (sized at construction).
  State x0_bar_;
  Vec3 omega0_bar_;
  Eigen::VectorXd u_bar_, lo_, hi_, grad_u_, g_fov_, g_z_, g_trial_;
  Eigen::MatrixXd hessian_, hessian_z_, cross_u_, cross_z_, fov_p_, jac_fov_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> jac_u_;
  Eigen::MatrixXd a_;  // QP rows: FOV (5N), then upper bounds, then lower bounds (nz each)
  Eigen::VectorXd b_, f_, delta_, dp_, b_static_, u_trial_, delta_soc_, row_z_;
  Eigen::VectorXd delta_c_;  // the feedback's plan U = Ū + B δ_c
};

}  // namespace pcvpc::controller
