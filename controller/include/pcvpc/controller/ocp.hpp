#pragma once
/// @file
/// The PCVPC optimal control problem (paper eq. (7)–(12), DESIGN §5) transcribed by single
/// shooting: the decision variables are the N inputs U = [u_0, …, u_{N-1}] (4N values, u = [c,
/// ω_b]); the states come from an RK4 rollout x_{k+1} = step(x_k, u_k) from the fixed x_0 (the
/// estimate).
///
///   J(U) = Σ_{k=1..N} w_k ‖r_x(x_k)‖² + Σ_{k=0..N-1} ‖r_u(u_k)‖²,   w_N = terminal_scale
///   r_x = [ σ √Q_s (s_c* − s*),  √Q_d (d − d*),  √Q_p s_c,  √Q_v (v_w − v*),  √Q_q e_q ]
///   r_u = [ √R_c (c − c*),  √R_ω (ω_b − ω*) ]
///   s_c* = [n(q_vw ⊗ q_wb ⊗ q_bc ⊗ q_cl)]_z     rotation-compensated image, eq. (9): q_vw = q_bc⁻¹
///          (the paper's virtual camera, on a body with identity attitude) or, with the landmark
///          frame set (setLandmarkFrame), q_vw = q̂_wl⁻¹: n_v = R_lw R_wb R_bc n = the bearing in
///          the landmark frame L, whose axes are those of a camera facing the tag (z_L into the
///          tag, x_L right, y_L down), so s* = 0 lies on the tag's normal. q_vw is a constant of
///          the problem: the residual stays linear in q_wb and in q_cl.
///   s_c  = [n(q_cl)]_z                            real image, eq. (10)
///   e_q  = quatErrorVector(q_wb, q*)              sign-safe attitude error, eq. (11)
///   σ    = d (q_s_scaling: distance), d* (reference_distance) or 1 (none)
///   Blind nodes (HorizonReference::blind, a gate's planned passage): no image residuals, no FOV.
///   FOV at k = 1..N (n = n(q_cl_k)):  n_x − s_max,x n_z ≤ 0,  s_min,x n_z − n_x ≤ 0,
///                                      n_y − s_max,y n_z ≤ 0,  s_min,y n_z − n_y ≤ 0,  n_z,min −
///                                      n_z ≤ 0
///
/// The autopilot's body-rate loop (OcpParams::rate_lag_s): U holds the *commanded* inputs (bounds
/// and regulariser apply to them); the RK4 step of interval k holds the *applied* input ũ_k = [c_k,
/// ω̄_k], ω̄_k the mean over the interval of the first-order response ω̇ = (ω_cmd − ω)/τ from the
/// rate ω_k at its start (RateLoopLag). ũ = L U + ω_0 terms is linear in U and lower triangular;
/// the derivatives below are taken w.r.t. ũ and carried to U by the adjoint of the filter, Lᵀ
/// (a backward first-order recursion per axis), the Gauss–Newton Hessian as Lᵀ H̃ L.
///
/// Derivatives are exact: the cost gradient by an adjoint (backward) sweep through the step
/// sensitivities Φ_k = ∂x_{k+1}/∂x_k, Γ_k = ∂x_{k+1}/∂u_k (PcvpcModel::stepWithSensitivities, which
/// includes the quaternion renormalisation); the FOV Jacobian by forward sensitivities ∂x_k/∂u_j.
///
/// The rollout is cached per U: NLopt evaluates objective and constraints at the same point, so the
/// second call reuses the states and sensitivities. No heap allocation after construction.

#include <Eigen/Core>
#include <array>
#include <limits>

#include "pcvpc/controller/controller_params.hpp"
#include "pcvpc/model/pcvpc_model.hpp"

namespace pcvpc::controller {

using model::Input;
using model::kNu;
using model::kNx;
using model::Quat;
using model::State;

constexpr int kMaxHorizon = 40;    ///< upper bound of OcpParams::horizon
constexpr int kFovPerNode = 5;     ///< FOV constraint rows per node
constexpr int kNumResiduals = 11;  ///< state residual rows per node
/// Parameters of the problem the solution depends on: p = [x_0 (12), ω_0 (3)], the initial state
/// and the body rate where the rate-loop lag starts.
constexpr int kNumParams = kNx + 3;

/// First-order model of the autopilot's body-rate loop, per axis ω̇ = (ω_cmd − ω)/τ, over steps of
/// length h with ω_cmd held:
///   ω⁺ = a ω + (1 − a) ω_cmd,   a = exp(−h/τ)
///   ω̄  = β ω + (1 − β) ω_cmd,   β = (τ/h)(1 − a)     (the step's mean rate)
/// τ = 0 is an axis without lag (a = β = 0).
struct RateLoopLag {
  RateLoopLag() = default;
  RateLoopLag(const Vec3& tau_s, double h_s);
  bool active = false;  ///< any τ > 0
  Vec3 a = Vec3::Zero(), beta = Vec3::Zero();
  /// Mean rate over the step from rate `omega` with command `cmd` [rad/s].
  Vec3 mean(const Vec3& omega, const Vec3& cmd) const {
    return beta.cwiseProduct(omega) + (Vec3::Ones() - beta).cwiseProduct(cmd);
  }
  /// Rate at the step's end [rad/s].
  Vec3 next(const Vec3& omega, const Vec3& cmd) const {
    return a.cwiseProduct(omega) + (Vec3::Ones() - a).cwiseProduct(cmd);
  }
  /// One step: the input the dynamics see for the commanded one (rates replaced by the step's
  /// mean rate, thrust unchanged); advances *omega to the step's end.
  Input apply(const Input& cmd, Vec3* omega) const {
    if (!active) return cmd;
    Input u = cmd;
    u.segment<3>(model::kIdxOmega) = mean(*omega, cmd.segment<3>(model::kIdxOmega));
    *omega = next(*omega, cmd.segment<3>(model::kIdxOmega));
    return u;
  }
};

/// The reference over the horizon, node k at time t_0 + k dt (k = 0..N).
struct HorizonReference {
  int num_nodes = 0;                           ///< N + 1
  std::array<Vec2, kMaxHorizon + 1> s_star;    ///< virtual-camera image reference [-]
  std::array<double, kMaxHorizon + 1> d_star;  ///< distance reference [m]
  std::array<Vec3, kMaxHorizon + 1> v_star;    ///< velocity reference in W [m/s]
  std::array<Quat, kMaxHorizon + 1> q_star;    ///< attitude reference q_wb*
  std::array<Input, kMaxHorizon + 1> u_star;   ///< input reference [c* m/s², ω* rad/s]
  /// Node k of a planned blind passage (a gate sequence: the reference itself has the target tag
  /// outside the FOV there): its image residuals (visual s_c* − s*, perception s_c) are off and
  /// its FOV rows are released (g = −1, zero Jacobian); distance, velocity and attitude still
  /// count. False everywhere for every other mission.
  std::array<bool, kMaxHorizon + 1> blind{};
};

/// Cost split into the paper's terms.
struct CostTerms {
  double visual = 0;      ///< L_vs: image + distance
  double perception = 0;  ///< L_p
  double action = 0;      ///< L_a: velocity + attitude
  double input = 0;       ///< input regulariser
  double total() const { return visual + perception + action + input; }
};

class OcpProblem {
 public:
  using Residual = Eigen::Matrix<double, kNumResiduals, 1>;
  using ResidualJacobian = Eigen::Matrix<double, kNumResiduals, kNx>;
  using FovValues = Eigen::Matrix<double, kFovPerNode, 1>;
  using FovJacobian = Eigen::Matrix<double, kFovPerNode, 4>;  // w.r.t. q_cl (w, x, y, z)

  OcpProblem(const OcpParams& params, const model::CameraMount& mount);

  int horizon() const { return n_; }
  double dt() const { return dt_; }
  int numVariables() const { return kNu * n_; }
  int numFovConstraints() const { return kFovPerNode * n_; }
  const OcpParams& params() const { return params_; }
  const model::PcvpcModel& model() const { return model_; }

  /// The landmark-frame visual objective: q_vw = q_wl⁻¹ for the estimated landmark frame q_wl
  /// (L → W, constant over the horizon: the landmark is static in W). Invalidates the cache.
  void setLandmarkFrame(const Quat& q_wl);
  /// Back to the paper's world-aligned virtual camera, q_vw = q_bc⁻¹.
  void clearLandmarkFrame();
  /// The rotation W → virtual camera of the visual objective.
  const Quat& virtualCameraRotation() const { return q_vw_; }

  /// Sets x_0 (the estimate) and invalidates the cache.
  void setInitialState(const State& x0);
  const State& initialState() const { return x0_; }
  /// The vehicle's body rate at x_0, where the rate-loop lag starts [rad/s]; not set or non-finite:
  /// zero (at rest). A constant of the problem: U does not change it.
  void setInitialRate(const Vec3& omega_b);
  /// The rate the rollout starts the lag from (zero when not set or non-finite) [rad/s].
  Vec3 initialRate() const { return omega0_.allFinite() ? omega0_ : Vec3::Zero(); }
  const RateLoopLag& rateLag() const { return lag_; }
  /// The input the dynamics of interval k saw in the last rollout (the command when there is no
  /// lag).
  const Input& appliedInput(int k) const { return ua_[k]; }
  /// Reference to fill in place (num_nodes = N + 1); call referenceChanged() afterwards.
  HorizonReference& reference() { return ref_; }
  const HorizonReference& reference() const { return ref_; }
  void referenceChanged() { cache_valid_ = false; }

  /// Input box bounds (per input, the same at every node).
  const Input& inputLower() const { return u_lo_; }
  const Input& inputUpper() const { return u_hi_; }

  /// Objective J(U); when grad != nullptr also ∂J/∂U (4N values).
  double cost(const double* U, double* grad);
  /// FOV constraints g(U) ≤ 0 (5N values, node-major, node 1 first); when jac != nullptr also the
  /// row-major Jacobian ∂g/∂U (5N × 4N, NLopt layout jac[i * 4N + j]) for the rows of nodes
  /// 1..jac_last_node (default all; rows of later nodes are left untouched).
  void fovConstraints(const double* U, double* g, double* jac, int jac_last_node = kMaxHorizon);
  /// Gauss–Newton Hessian 2 Σ J_rᵀ J_r of the objective at U (4N × 4N, full symmetric). With
  /// fov_g and fov_jac also what fovConstraints(U, fov_g, fov_jac) writes, from the same forward
  /// sensitivities (one O(N²) sweep instead of two).
  void gaussNewtonHessian(const double* U, Eigen::MatrixXd* H, double* fov_g = nullptr,
                          double* fov_jac = nullptr);
  /// Derivatives w.r.t. the parameters p = [x_0, ω_0] (kNumParams columns) at U, for a
  /// parametric (real-time-iteration) QP:
  ///   cross: the Gauss–Newton mixed second derivative ∂²J_GN/∂U∂p (4N × kNumParams), i.e. the
  ///          first-order change of ∂J/∂U with p in the Gauss–Newton model, Σ_k S_kᵀ W_k T_k
  ///          with S_k = ∂x_k/∂U, T_k = ∂x_k/∂p, W_k = 2 J_rᵀ J_r;
  ///   fov:   the FOV Jacobian ∂g/∂p (5N × kNumParams, node-major as fovConstraints).
  void parameterSensitivities(const double* U, Eigen::MatrixXd* cross, Eigen::MatrixXd* fov);

  /// Rolls out U (cached); states(k), k = 0..N, are valid afterwards.
  void rollout(const double* U, bool with_sensitivities);
  const State& state(int k) const { return xs_[k]; }
  /// Cost terms at U.
  CostTerms costTerms(const double* U);
  /// max_k,i g_i(x_k) at U (≤ 0 when feasible).
  double maxFovViolation(const double* U);
  /// min over nodes 1..N of the FOV margin in normalised image coordinates at U (≥ 0 inside;
  /// negative outside, −1 behind the camera).
  double minImageMargin(const double* U);

  /// Residuals (and optionally ∂r/∂x) of the state cost at node k (weights applied, w_k included).
  void stateResidual(int k, const State& x, Residual* r, ResidualJacobian* J) const;
  /// FOV constraint values (and optionally ∂g/∂q_cl) of a state.
  void fovAt(const State& x, FovValues* g, FovJacobian* J) const;
  /// Real-camera image coordinates [n(q_cl)]_z of a state.
  static Vec2 imageOf(const State& x);

 private:
  bool cacheHit(const double* U, bool need_sens) const;
  /// v ← Lᵀ v for a vector v over U (4N values, contiguous): the applied-input derivative of a
  /// function carried to the commands.
  void lagAdjoint(double* v) const;
  /// Rows of node k (1..N) of the FOV Jacobian (NLopt layout) from ∂g/∂q_cl and sens_[j] =
  /// ∂x_k/∂u_j, j < k.
  void fovJacobianRows(int k, const FovJacobian& Jq, double* jac);
  double inputCost(int k, const Input& u, Input* grad) const;
  /// fovAt for node k, released (g = −1, J = 0) at a blind node of the reference.
  void fovAtNode(int k, const State& x, FovValues* g, FovJacobian* J) const;

  OcpParams params_;
  model::PcvpcModel model_;
  int n_;
  double dt_;
  Quat q_bc_, q_cb_;
  Quat q_vw_;  // W → virtual camera of the visual objective: q_cb_ (paper) or q_wl⁻¹
  Input u_lo_, u_hi_;
  Input sqrt_r_;  // √R per input
  // √weights of the state residual rows, without the terminal factor.
  Residual sqrt_w_;
  double sqrt_terminal_;
  int scaling_;  // 0 distance, 1 reference distance, 2 none

  State x0_;
  Vec3 omega0_ = Vec3::Zero();
  RateLoopLag lag_;
  HorizonReference ref_;

  // Rollout cache.
  Eigen::VectorXd cached_u_;
  bool cache_valid_ = false;
  bool cache_sens_ = false;
  std::array<State, kMaxHorizon + 1> xs_;
  std::array<Input, kMaxHorizon> ua_;  // applied inputs
  std::array<model::StateJacobian, kMaxHorizon> phi_;
  std::array<model::InputJacobian, kMaxHorizon> gamma_;
  // Forward sensitivities ∂x_k/∂u_j (j < k), overwritten node by node.
  std::array<model::InputJacobian, kMaxHorizon> sens_;
  // Gauss–Newton curvature of the state cost from node k on, M_k = W_k + Φ_kᵀ M_{k+1} Φ_k.
  std::array<model::StateJacobian, kMaxHorizon + 1> curv_;
  // ∂x_k/∂p, k = 0..N (parameterSensitivities).
  using ParamSens = std::array<Eigen::Matrix<double, kNx, kNumParams>, kMaxHorizon + 1>;
  ParamSens param_sens_;
};

}  // namespace pcvpc::controller
