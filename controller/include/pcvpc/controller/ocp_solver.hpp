#pragma once
/// @file
/// Solvers of the single-shooting OCP (ocp.hpp) behind one interface (STYLE habit 8: several NLopt
/// algorithms, and test doubles, implement it).

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "pcvpc/controller/controller_params.hpp"
#include "pcvpc/controller/ocp.hpp"

namespace nlopt {
class opt;
}

namespace pcvpc::controller {

/// How a solve ended, and so which inputs a plan carries. The controller node maps these to
/// mpc_plan_t::STATUS_* when it fills MPC_PLAN; the library never sees the message.
enum class SolveStatus {
  kOk,             ///< converged (or a stopping tolerance reached): iterate used
  kMaxEval,        ///< stopped by maxeval / maxtime: iterate used
  kRoundoff,       ///< NLopt roundoff_limited: last iterate used
  kFailedShifted,  ///< solver failed: the shifted previous plan is used
  kInfeasible,     ///< iterate violates the FOV constraint: the shifted previous plan is used
  kPenalty,        ///< the hard-FOV solve failed or ended infeasible; the L1-penalty solve's
                   ///< iterate is used (PenaltyOcpSolver; MpcController only)
};

/// Outcome of one solve.
struct SolveResult {
  /// kOk, kMaxEval or kRoundoff when the iterate is usable, else kFailedShifted (the caller
  /// falls back to the shifted previous plan). The solver never returns kInfeasible: judging the
  /// FOV constraint against a tolerance is MpcController's.
  SolveStatus status = SolveStatus::kOk;
  int nlopt_code = 0;   ///< nlopt_result of the run (negative: failure)
  int evaluations = 0;  ///< objective evaluations
  double cost = 0.0;    ///< objective at the returned U
  std::string message;  ///< why it failed ("" on success)
  bool usable() const;  ///< status is kOk, kMaxEval or kRoundoff
};

/// Move blocking (SolverParams::move_blocks): block b holds one input change δ_b over the intervals
/// [start(b), start(b + 1)), U = U_0 + B δ. Shared by the hard and the penalty solvers.
class MoveBlocks {
 public:
  /// Empty `lengths`: one block per interval. Throws std::invalid_argument unless the lengths
  /// are positive and sum to `horizon`.
  MoveBlocks(const std::vector<int>& lengths, int horizon);
  int count() const { return static_cast<int>(start_.size()) - 1; }
  /// First interval of block b (b = count(): the horizon).
  int start(int b) const { return start_[static_cast<std::size_t>(b)]; }
  const std::vector<int>& starts() const { return start_; }
  /// u = u0 + B δ (kNu values per interval in u0 and u, per block in delta).
  void expand(const Eigen::VectorXd& u0, const Eigen::VectorXd& delta, Eigen::VectorXd* u) const;
  /// Bᵀ v: per-interval values (kNu each) summed over each block.
  void sumOverBlocks(const double* per_interval, double* per_block) const;
  /// The same two on a list of block starts (a solver keeping only the starts).
  static void expandWith(const std::vector<int>& start, const Eigen::VectorXd& u0,
                         const Eigen::VectorXd& delta, Eigen::VectorXd* u);
  static void sumWith(const std::vector<int>& start, const double* per_interval, double* per_block);

 private:
  std::vector<int> start_;
};

class OcpSolver {
 public:
  virtual ~OcpSolver() = default;
  virtual std::string name() const = 0;
  /// Minimises problem's objective subject to its FOV constraints and input bounds, starting from
  /// U (4N values); writes the result into U. `warm_started`: U is the shifted previous solution
  /// (close to the optimum), not a cold guess. Never throws.
  virtual SolveResult solve(OcpProblem& problem, Eigen::VectorXd& U, bool warm_started) = 0;

  /// Solvers that split a solve into a preparation before the estimate and a short feedback
  /// after it (the real-time iteration, rti_solver.hpp) override these; the others do all their
  /// work in solve().
  virtual bool supportsPreparation() const { return false; }
  /// Prepares for the problem as currently set (predicted x_0, ω_0 and reference) around the
  /// warm start U_warm; false when nothing could be prepared.
  virtual bool prepare(OcpProblem& /*problem*/, const Eigen::VectorXd& /*U_warm*/) { return false; }
  virtual bool prepared() const { return false; }
  virtual void invalidatePreparation() {}
  /// The feedback for the problem's actual x_0 and ω_0 from the last preparation (same
  /// reference); writes the plan into U. Without a preparation: kFailedShifted.
  virtual SolveResult feedback(OcpProblem& /*problem*/, Eigen::VectorXd& /*U*/) {
    SolveResult r;
    r.status = SolveStatus::kFailedShifted;
    r.message = "solver has no preparation step";
    return r;
  }
};

/// NLopt gradient-based algorithms on the OCP. With the Gauss–Newton preconditioner the decision
/// variables are z with U = U_warm + L⁻ᵀ z (L Lᵀ = Gauss–Newton Hessian at U_warm + Levenberg
/// term): SLSQP's initial identity quasi-Newton matrix then equals the Gauss–Newton Hessian, so its
/// first step is a Gauss–Newton SQP step. The input bounds become linear rows of the one
/// mconstraint that also holds the FOV rows.
///
/// Constraint screening: the dense QP inside SLSQP (and the dual inside CCSA) costs grow with the
/// number of rows, so each run is handed only the rows near activity at the warm start (see
/// SolverParams::screen_*) when the start is warm (a shifted previous optimum). After a run every
/// FOV row at every node and every bound is checked; violated rows are added and the run repeated
/// from the warm start; the last allowed run hands every row. Cold starts hand every row.
///
/// Move blocking (SolverParams::move_blocks): U = U_warm + B δ, δ holding one input change per
/// block of intervals; z then parametrises δ, and a block's bound rows are the tightest of its
/// intervals.
///
/// Feasibility re-run: when a usable result still violates a FOV row by more than fov_tolerance
/// (SLSQP stopping on its objective tolerance), the whole solve runs once more, warm, from it.
class NloptOcpSolver : public OcpSolver {
 public:
  enum class Algorithm { kSlsqp, kCcsaq, kMma, kAuglagSlsqp, kAuglagLbfgs };

  /// "slsqp", "ccsaq", "mma", "auglag_slsqp", "auglag_lbfgs"; throws std::invalid_argument else.
  static Algorithm parseAlgorithm(const std::string& name);

  NloptOcpSolver(Algorithm algorithm, const SolverParams& params, int num_variables,
                 int num_fov_constraints);
  ~NloptOcpSolver() override;

  std::string name() const override;
  SolveResult solve(OcpProblem& problem, Eigen::VectorXd& U, bool warm_started) override;

  /// Rows handed to NLopt in the last run (FOV rows + bound rows) and solver runs of the last
  /// solve.
  int lastRows() const { return last_rows_; }
  int lastRounds() const { return last_rounds_; }

 private:
  /// One solve: screened rows, repeated with the rows it missed (screen_max_rounds).
  SolveResult solveOnce(OcpProblem& problem, Eigen::VectorXd& U, bool warm_started);
  using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  static double objectiveThunk(unsigned n, const double* z, double* grad, void* data);
  static void constraintThunk(unsigned m, double* c, unsigned n, const double* z, double* grad,
                              void* data);
  int numBlocks() const;
  void toInputs(const double* z);  // δ = T z, u_ = u_ws_ + B δ
  // Bᵀ x: per-interval values (kNu each) summed over each block.
  void sumOverBlocks(const double* per_interval, double* per_block) const;
  // Largest excess over the upper (lo − u below the lower) bound of block variable jz's input in
  // the intervals of its block.
  double boundExcess(int jz, bool upper, const Eigen::VectorXd& u) const;
  void selectRows(bool screen);  // screening at the warm start (all rows when !screen)
  bool addViolatedRows();        // after a run; true when rows were added
  void installConstraint();      // hands the selected rows to NLopt

  Algorithm algorithm_;
  SolverParams params_;
  bool precondition_;
  int nv_, nfov_;
  int nz_;                        // decision variables: kNu per move block
  std::vector<int> block_start_;  // first interval of each block, then the horizon
  std::unique_ptr<nlopt::opt> opt_;
  std::unique_ptr<nlopt::opt> local_;
  OcpProblem* problem_ = nullptr;  // valid during solve()
  // Workspace (sized at construction).
  Eigen::VectorXd u_ws_, u_, delta_, grad_u_, lo_, hi_, g_all_;
  Eigen::MatrixXd hessian_;          // Gauss–Newton Hessian in U (4N × 4N)
  Eigen::MatrixXd hessian_b_;        // H B
  Eigen::MatrixXd hessian_z_;        // Bᵀ H B + Levenberg term
  Eigen::LLT<Eigen::MatrixXd> llt_;  // L Lᵀ = Bᵀ H B; U = U_ws + B L⁻ᵀ z
  RowMajorMatrix jac_u_;
  Eigen::MatrixXd jac_sel_t_;  // selected FOV rows, Bᵀ Jᵀ (n_z × rows), then L⁻¹ applied
  RowMajorMatrix bound_rows_;  // rows of T = L⁻ᵀ for the selected bound rows (upper, then lower)
  std::vector<double> z_, zlo_, zhi_, tol_;
  std::vector<int> fov_sel_, upper_sel_, lower_sel_;  // selected FOV rows / bounded block vars
  int last_node_ = 0;                                 // last node with a selected FOV row
  std::vector<char> fov_in_, upper_in_, lower_in_;
  int last_rows_ = 0;
  int last_rounds_ = 0;
  Eigen::VectorXd u_retry_;  ///< the feasibility re-run's iterate
};

/// Builds the solver selected by params.algorithm for the problem dimensions.
std::unique_ptr<OcpSolver> makeSolver(const SolverParams& params, const OcpProblem& problem);

}  // namespace pcvpc::controller
