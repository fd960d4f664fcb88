#pragma once
/// @file
/// One receding-horizon step of PCVPC without any transport: reference from the mission clock,
/// warm start by shifting the previous plan in time (hover the first time), one solve, and the
/// fallback to the shifted previous plan when the solve fails or its iterate violates the FOV
/// constraint (DESIGN §5). An unusable reference (ReferenceGenerator::generate) is not solved
/// against at all: the previous plan is kept, marked reference_valid = false.

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>

#include "pcvpc/controller/controller_params.hpp"
#include "pcvpc/controller/ocp.hpp"
#include "pcvpc/controller/ocp_solver.hpp"
#include "pcvpc/controller/reference_generator.hpp"

namespace pcvpc::controller {

/// A solved (or fallen-back) plan; u[k] is held on [t_s + k dt, t_s + (k+1) dt), t_s = start_utime.
struct Plan {
  bool valid = false;
  std::int64_t estimate_utime = 0;  ///< estimate the plan was solved from [us]
  std::int64_t start_utime = 0;     ///< time of node 0 (≥ estimate_utime) [us]
  int horizon = 0;
  double dt_s = 0.0;
  std::array<State, kMaxHorizon + 1> x;  ///< predicted states, x[0] = estimate propagated to start
  std::array<Input, kMaxHorizon> u;      ///< inputs
  std::array<Vec2, kMaxHorizon + 1> s_pred;  ///< predicted real-camera image coordinates
  CostTerms cost;
  double solve_ms = 0.0;  ///< wall time of solve() — estimate to plan [ms] (measurement only)
  /// Wall time of the preparation this plan's solve used [ms]: done ahead by prepare() when
  /// prepared_ahead, else inside solve() (and so part of solve_ms); 0 for solvers without one.
  double prepare_ms = 0.0;
  bool prepared_ahead = false;  ///< the solve was a feedback on a preparation made ahead
  Vec3 omega0 = Vec3::Zero();   ///< body rate at x[0] where the rate-loop lag starts [rad/s]
  double mission_time_s = 0.0;  ///< mission clock at node 0 [s]
  int evaluations = 0;          ///< objective evaluations
  SolveStatus status = SolveStatus::kOk;
  int nlopt_code = 0;
  bool fallback = false;        ///< true when u is the shifted previous plan
  bool reference_valid = true;  ///< false: the last request's reference was unusable, not solved
  bool cold_start = false;      ///< the solve started from hover, not the shifted previous plan
  double max_violation = 0.0;   ///< max FOV constraint value over nodes 1..N (≤ 0 feasible)
  double min_image_margin = 0.0;
  std::string message;  ///< solver message when it failed
};

/// One solve request. The plan starts at start_utime; the estimate (taken at estimate_utime) is
/// propagated there with the command the vehicle holds meanwhile (playback-delay and latency
/// compensation: the plan's intervals then coincide with the playback ticks).
struct SolveRequest {
  State x_estimate = State::Zero();  ///< [v_w, q_wb, q_cl, d] at estimate_utime
  Vec3 omega_b = Vec3::Zero();       ///< estimated body rate, seeds the first warm start [rad/s]
  std::int64_t estimate_utime = 0;   ///< [us]
  std::int64_t start_utime = 0;      ///< node 0 of the plan, ≥ estimate_utime [us]
  Input u_held = Input(model::kGravity, 0.0, 0.0, 0.0);  ///< command held until start_utime
  double mission_time_s = 0.0;                           ///< mission clock at start_utime [s]
  /// The mission clock's rate ṡ at start_utime and its derivative s̈ [1/s]: 1 and 0 on schedule,
  /// below 1 while a resumed mission catches up with it (model::TimeScale, MissionClock).
  double mission_rate = 1.0;
  double mission_rate_dot = 0.0;
  /// The landmark frame L → W as the estimate gives it, q_wb ⊗ q_bc ⊗ q_ct (NaN: the estimate
  /// has no valid orientation). Used with ocp.landmark_orientation_objective: the last valid one
  /// is held (the landmark is static in W).
  Quat q_wl = Quat(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0, 0.0);
  /// Gate sequence: index in the course of the tag the estimate's feature is (−1: keep the
  /// current one). A change is a handover (ReferenceGenerator::setTarget).
  int target_index = -1;
};

class MpcController {
 public:
  /// Uses `solver` when given (tests inject doubles), else the one selected by params.solver.
  /// Builds the controller for `params` with its FOV bound clamped to the lens
  /// (withLensFovBound).
  explicit MpcController(const ControllerParams& params,
                         std::unique_ptr<OcpSolver> solver = nullptr);

  /// Solves the request: predicts to start_utime, references from the mission clock, warm start,
  /// solve, fallback. With an unusable reference nothing is solved: plan() keeps the previous
  /// plan's inputs and timing with reference_valid = false, status kFailedShifted, fallback set
  /// (not counted in failures(), which counts the solver's).
  const Plan& solve(const SolveRequest& request);
  /// Solves from x0 = [v_w, q_wb, q_cl, d] at estimate_utime (plan starts there), mission time t
  /// [s]; omega_b (the estimated body rate) only seeds the first warm start.
  const Plan& solve(const State& x0, const Vec3& omega_b, std::int64_t estimate_utime,
                    double mission_time_s);

  /// Preparation ahead of the next solve (solvers with supportsPreparation(), the real-time
  /// iteration): linearises along the current plan shifted to start_utime, from the state and
  /// body rate that plan predicts there, against the reference at mission_time_s. A solve()
  /// whose request starts within kPreparedStartTolUs of start_utime (warm, same previous plan,
  /// same mission clock) then only runs the feedback; any other solve() prepares itself.
  /// false (nothing prepared) without a previous plan, with a solver without a preparation step
  /// or an unusable reference.
  bool prepare(std::int64_t start_utime, double mission_time_s) {
    return prepare(start_utime, model::TimeScale{mission_time_s, 1.0, 0.0});
  }
  bool prepare(std::int64_t start_utime, const model::TimeScale& mission_clock);
  /// How far a request's plan start may be from the prepared one [us]: the reference and warm
  /// start are then off by at most this, the state difference is in δx_0.
  static constexpr std::int64_t kPreparedStartTolUs = 2000;
  /// Wall time of the last prepare() call [ms] and preparations made ahead that no solve used.
  double lastPrepareMs() const { return last_prepare_ms_; }
  std::int64_t discardedPreparations() const { return discarded_preparations_; }
  /// Successful prepare() calls, and the longest of them [ms], since construction.
  std::int64_t preparations() const { return preparations_; }
  double maxPrepareMs() const { return max_prepare_ms_; }
  /// The previous plan's prediction of the state and body rate at utime (its inputs through the
  /// rate-loop lag from x[0]).
  State predictAlongPlan(const Plan& plan, std::int64_t utime, Vec3* omega_b) const;

  const Plan& plan() const { return plan_; }
  const HorizonReference& reference() const { return problem_.reference(); }
  /// Solves whose hard-FOV run failed or ended infeasible (each then tried the penalty solve).
  std::int64_t failures() const { return failures_; }
  /// Plans taken from the L1-penalty solve, and shifted previous plans published.
  std::int64_t penaltyPlans() const { return penalty_plans_; }
  std::int64_t shiftedPlans() const { return shifted_plans_; }
  OcpProblem& problem() { return problem_; }
  const ReferenceGenerator& referenceGenerator() const { return refgen_; }
  /// Empty, or the line saying that ocp.s_min/s_max reached outside the lens's undistorted image
  /// and what they were clamped to (withLensFovBound).
  const std::string& fovWarning() const { return fov_warning_; }
  OcpSolver& solver() { return *solver_; }
  /// The landmark frame the visual objective uses (ocp.landmark_orientation_objective, gate reach,
  /// once an estimate carried one); false while it uses the paper's world-aligned camera.
  bool usesLandmarkFrame() const { return has_q_wl_; }
  const Quat& landmarkFrame() const { return q_wl_; }

  /// Forgets the previous plan: the next solve starts from hover (cold start).
  void reset() {
    has_previous_ = false;
    prepared_ = false;
  }
  /// Cold-start every solve (tests comparing warm and cold starts).
  void setAlwaysColdStart(bool cold) { always_cold_ = cold; }

  /// The estimate propagated with u over [0, duration_s] (RK4 steps of at most 10 ms). With a
  /// rate-loop lag (OcpParams::rate_lag_s) and a finite *omega_b, the body rate follows the
  /// commanded one through the lag and *omega_b is advanced to the end.
  State predict(const State& x, const Input& u, double duration_s, Vec3* omega_b) const;
  /// Inputs of `previous` re-timed to start at utime (linear interpolation of the
  /// piecewise-constant sequence, the last input repeated past the end); writes 4N values into U.
  static void shiftInputs(const Plan& previous, std::int64_t utime, Eigen::VectorXd* U);

 private:
  void hoverWarmStart(const Vec3& omega_b, Eigen::VectorXd* U) const;
  /// Takes the request's landmark frame (when the objective is on and it is valid) into the
  /// problem and the reference generator.
  void updateLandmarkFrame(const Quat& q_wl);
  /// ocp.heading_virtual_camera: the OCP's virtual camera for the horizon starting at mission
  /// time t, the one the reference generator's s* is in (ReferenceGenerator::virtualCameraFrame).
  void useHeadingCamera(double mission_time_s);
  void fillPlan(const Eigen::VectorXd& U);

  std::string fov_warning_;  // before params_: its initialiser writes it
  ControllerParams params_;
  OcpProblem problem_;
  ReferenceGenerator refgen_;
  std::unique_ptr<OcpSolver> solver_;
  std::unique_ptr<OcpSolver> penalty_solver_;  // nullptr without solver.penalty_fallback
  bool has_q_wl_ = false;
  Quat q_wl_ = Quat::Identity();
  Plan plan_;
  Plan previous_;
  bool has_previous_ = false;
  bool always_cold_ = false;
  std::int64_t failures_ = 0;
  std::int64_t penalty_plans_ = 0;
  std::int64_t shifted_plans_ = 0;
  Eigen::VectorXd u_warm_, u_, u_penalty_;
  // The preparation made ahead: for which plan start and mission time, from which previous plan.
  bool prepared_ = false;
  std::int64_t prepared_start_utime_ = 0;
  double prepared_mission_time_s_ = 0.0;
  double prepared_mission_rate_ = 1.0;
  std::int64_t prepared_generation_ = -1;
  std::int64_t generation_ = 0;  // counts the plans stored in previous_
  double prepared_ms_ = 0.0;
  double last_prepare_ms_ = 0.0;
  std::int64_t discarded_preparations_ = 0;
  std::int64_t preparations_ = 0;
  double max_prepare_ms_ = 0.0;
};

}  // namespace pcvpc::controller
