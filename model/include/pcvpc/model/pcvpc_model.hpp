#pragma once
/// @file
/// The 12-state PCVPC model (DESIGN §4, paper eqs. (4)–(6) with both corrections):
///   x = [v_w(3), q_wb(4, w x y z), q_cl(4, w x y z), d(1)],  u = [c, ω_b(3)].
///
///   v̇_w  = q_wb ⊙ (0, 0, c) + g_w
///   q̇_wb = ½ q_wb ⊗ (0, ω_b)               correction (a): body rates multiply on the right
///   v_c  = q_bc⁻¹ ⊙ (q_wb⁻¹ ⊙ v_w + ω_b × p_b^{cb}),  ω_c = q_bc⁻¹ ⊙ ω_b
///   n    = q_cl ⊙ e_z,  w = -ω_c - (n × v_c)/d,  w⊥ = w - (n·w) n
///   q̇_cl = ½ (0, w⊥) ⊗ q_cl                correction (b): 4-vector form, C-frame rate on the left
///   ḋ    = -n · v_c
///
/// f() uses the quaternion components as given (no normalisation inside f); step() renormalises
/// both quaternions after the RK4 step, and its sensitivities are the exact derivatives of step()
/// including that normalisation.

#include <Eigen/Core>

#include "pcvpc/model/camera.hpp"
#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::model {

constexpr int kNx = 12;  ///< state dimension
constexpr int kNu = 4;   ///< input dimension
/// Offsets into the state vector.
constexpr int kIdxV = 0;
constexpr int kIdxQwb = 3;
constexpr int kIdxQcl = 7;
constexpr int kIdxD = 11;
/// Offsets into the input vector.
constexpr int kIdxThrust = 0;
constexpr int kIdxOmega = 1;

using State = Eigen::Matrix<double, kNx, 1>;
using Input = Eigen::Matrix<double, kNu, 1>;
using StateJacobian = Eigen::Matrix<double, kNx, kNx>;
using InputJacobian = Eigen::Matrix<double, kNx, kNu>;

constexpr double kGravity = 9.81;  ///< |g_w| [m/s^2], g_w = (0, 0, -kGravity)

/// Named view of a state vector.
struct StateView {
  Vec3 v_w;
  Quat q_wb;
  Quat q_cl;
  double d;
};
State packState(const Vec3& v_w, const Quat& q_wb, const Quat& q_cl, double d);
StateView unpackState(const State& x);
Input packInput(double c, const Vec3& omega_b);

class PcvpcModel {
 public:
  explicit PcvpcModel(const CameraMount& mount = CameraMount(), double gravity = kGravity);

  const CameraMount& mount() const { return mount_; }

  /// Continuous dynamics ẋ = f(x, u).
  State f(const State& x, const Input& u) const;
  /// Analytic Jacobians A = ∂f/∂x (12×12), B = ∂f/∂u (12×4). Either pointer may be null.
  void jacobians(const State& x, const Input& u, StateJacobian* A, InputJacobian* B) const;

  /// One RK4 step of length dt [s] with u held constant, then both quaternions renormalised.
  State step(const State& x, const Input& u, double dt) const;
  /// step() and its exact sensitivities Phi = ∂x⁺/∂x, Gamma = ∂x⁺/∂u.
  State stepWithSensitivities(const State& x, const Input& u, double dt, StateJacobian* Phi,
                              InputJacobian* Gamma) const;

  /// Camera-frame linear and angular velocity (eq. (6)).
  void cameraTwist(const Quat& q_wb, const Vec3& v_w, const Vec3& omega_b, Vec3* v_c,
                   Vec3* omega_c) const;

  /// Rotation-compensated ("virtual camera") image coordinates, eq. (9):
  /// s_c* = [n(q_bc⁻¹ ⊗ q_wb ⊗ q_bc ⊗ q_cl)]_z.
  Vec2 compensatedImage(const Quat& q_wb, const Quat& q_cl) const;

 private:
  /// f(x, u) and, when kWithJacobians, its Jacobians (each pointer may be null): one kernel so
  /// that f, jacobians and the RK4 sensitivities can never disagree.
  template <bool kWithJacobians>
  void evaluate(const State& x, const Input& u, State* xd, StateJacobian* A,
                InputJacobian* B) const;

  CameraMount mount_;
  double gravity_;
  Mat3 R_cb_;  ///< rotation matrix of q_bc⁻¹ (camera <- body), cached
};

}  // namespace pcvpc::model
