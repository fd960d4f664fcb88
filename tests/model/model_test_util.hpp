#pragma once
/// @file
/// Shared helpers for the core model tests: random draws, central finite differences, a readable
/// reference implementation of the model written directly from DESIGN §4 with Eigen quaternion
/// products (with switches for the paper's printed orderings), and a rigid-body geometry oracle.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>
#include <random>

#include "pcvpc/model/bearing.hpp"
#include "pcvpc/model/pcvpc_model.hpp"
#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::model::test {

inline Quat randomUnitQuat(std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Quat q(g(rng), g(rng), g(rng), g(rng));
  q.normalize();
  return q;
}

inline double uniform(std::mt19937& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

inline Vec3 randomVec(std::mt19937& rng, double lo, double hi) {
  return Vec3(uniform(rng, lo, hi), uniform(rng, lo, hi), uniform(rng, lo, hi));
}

/// Central finite-difference Jacobian of fn: R^N -> R^M at x with step h.
template <int M, int N>
Eigen::Matrix<double, M, N> centralDifference(
    const std::function<Eigen::Matrix<double, M, 1>(const Eigen::Matrix<double, N, 1>&)>& fn,
    const Eigen::Matrix<double, N, 1>& x, double h) {
  Eigen::Matrix<double, M, N> J;
  for (int j = 0; j < N; ++j) {
    Eigen::Matrix<double, N, 1> xp = x, xm = x;
    xp[j] += h;
    xm[j] -= h;
    J.col(j) = (fn(xp) - fn(xm)) / (2.0 * h);
  }
  return J;
}

/// Relative error ‖A − B‖_F / max(‖B‖_F, 1e-300).
template <class MA, class MB>
double relativeError(const MA& a, const MB& b) {
  return (a - b).norm() / std::max(b.norm(), 1e-300);
}

/// Which attitude / bearing orderings the reference model uses.
enum class AttitudeOrder {
  kBodyRateRight,  ///< q̇_wb = ½ q_wb ⊗ (0, ω_b)   (DESIGN §4, correction (a))
  kPrintedLeft,    ///< q̇_wb = ½ (0, ω_b) ⊗ q_wb   (paper eq. (4) as printed)
};
enum class BearingOrder {
  kCameraRateLeft,  ///< q̇_cl = ½ (0, w⊥) ⊗ q_cl    (DESIGN §4, correction (b))
  kCameraRateRight,  ///< q̇_cl = ½ q_cl ⊗ (0, w⊥)    (C-frame rate multiplied on the wrong side)
  kPrintedTangent2,  ///< q̇_cl = ½ q_cl ⊗ (0, Nᵀw, 0): the printed 2-vector ½ Nᵀ w read as the
                     ///< x-y rate of the L frame (an equivalent reading, see the test)
};

/// Readable reference f(x, u) for unit quaternions, straight from DESIGN §4 with Eigen products.
inline State referenceF(const CameraMount& mount, double gravity, const State& x, const Input& u,
                        AttitudeOrder att = AttitudeOrder::kBodyRateRight,
                        BearingOrder brg = BearingOrder::kCameraRateLeft) {
  const StateView s = unpackState(x);
  const double c = u[kIdxThrust];
  const Vec3 omega_b = u.segment<3>(kIdxOmega);
  const Quat q_bc = mount.q_bc.normalized();
  auto pure = [](const Vec3& v) { return Quat(0.0, v.x(), v.y(), v.z()); };

  State xd;
  xd.segment<3>(kIdxV) = s.q_wb * Vec3(0, 0, c) + Vec3(0, 0, -gravity);
  const Quat dq_wb =
      att == AttitudeOrder::kBodyRateRight ? s.q_wb * pure(omega_b) : pure(omega_b) * s.q_wb;
  xd.segment<4>(kIdxQwb) = 0.5 * toWxyz(dq_wb);

  const Vec3 v_c = q_bc.conjugate() * (s.q_wb.conjugate() * s.v_w + omega_b.cross(mount.p_cb_b));
  const Vec3 omega_c = q_bc.conjugate() * omega_b;
  const Vec3 n = s.q_cl * Vec3::UnitZ();
  const Vec3 w = -omega_c - n.cross(v_c) / s.d;
  const Vec3 w_perp = w - n.dot(w) * n;
  Quat dq_cl(0.0, 0.0, 0.0, 0.0);
  switch (brg) {
    case BearingOrder::kCameraRateLeft:
      dq_cl = pure(w_perp) * s.q_cl;
      break;
    case BearingOrder::kCameraRateRight:
      dq_cl = s.q_cl * pure(w_perp);
      break;
    case BearingOrder::kPrintedTangent2: {
      const Eigen::Matrix<double, 3, 2> N = tangentBasisOf(s.q_cl);
      const Vec2 r = N.transpose() * w;
      dq_cl = s.q_cl * pure(Vec3(r.x(), r.y(), 0.0));
      break;
    }
  }
  xd.segment<4>(kIdxQcl) = 0.5 * toWxyz(dq_cl);
  xd[kIdxD] = -n.dot(v_c);
  return xd;
}

/// RK4 + renormalisation with the reference f (for the printed-ordering variants).
inline State referenceStep(const CameraMount& mount, double gravity, const State& x, const Input& u,
                           double dt, AttitudeOrder att, BearingOrder brg) {
  auto f = [&](const State& y) { return referenceF(mount, gravity, y, u, att, brg); };
  const State k1 = f(x);
  const State k2 = f(x + 0.5 * dt * k1);
  const State k3 = f(x + 0.5 * dt * k2);
  const State k4 = f(x + dt * k3);
  State xn = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  xn.segment<4>(kIdxQwb).normalize();
  xn.segment<4>(kIdxQcl).normalize();
  return xn;
}

/// Geometry oracle: a rigid body flying a smooth non-planar path obtained by differential flatness
/// from p(t) = p0 + A ⊙ sin(ω t + φ) and a time-varying yaw, thrust along z_B.
///
/// The inputs are sampled at the midpoint of each step and held for the step (zero-order hold, as
/// the controller and the simulator apply them). The truth is then propagated *exactly* for that
/// piecewise-constant input, independently of the bearing model: R_{k+1} = R_k Exp(ω_k dt)
/// (constant body rates), and v, p by 6-point Gauss–Legendre quadrature of
/// a(τ) = R_k Exp(ω_k τ) (0, 0, c_k) + g_w (exact to ~1e-20 for |ω| dt ≪ 1). Bearing and distance
/// follow from positions: p_c = R_wcᵀ (L_w − p_w − R_wb p_cb_b).
class RigidBodyOracle {
 public:
  explicit RigidBodyOracle(const CameraMount& mount, double gravity = kGravity)
      : mount_(mount), g_(0.0, 0.0, -gravity) {
    mount_.q_bc.normalize();
    p_ = position(0.0);
    v_ = velocity(0.0);
    R_ = attitude(0.0);
    landmark_w_ = p_ + Vec3(6.0 * std::cos(yaw(0.0)), 6.0 * std::sin(yaw(0.0)), 0.4) +
                  Vec3(-0.3 * std::sin(yaw(0.0)), 0.3 * std::cos(yaw(0.0)), 0.0);
  }

  // Reference path (flat outputs) and its analytic derivatives.
  Vec3 position(double t) const {
    return Vec3(1.5 * std::sin(1.3 * t + 0.4), 1.0 * std::sin(1.7 * t + 1.1),
                2.0 + 0.5 * std::sin(3.1 * t + 0.7));
  }
  Vec3 velocity(double t) const {
    return Vec3(1.5 * 1.3 * std::cos(1.3 * t + 0.4), 1.0 * 1.7 * std::cos(1.7 * t + 1.1),
                0.5 * 3.1 * std::cos(3.1 * t + 0.7));
  }
  Vec3 acceleration(double t) const {
    return Vec3(-1.5 * 1.69 * std::sin(1.3 * t + 0.4), -1.0 * 2.89 * std::sin(1.7 * t + 1.1),
                -0.5 * 9.61 * std::sin(3.1 * t + 0.7));
  }
  double yaw(double t) const { return 0.6 + 0.3 * t + 0.5 * std::sin(0.9 * t); }
  /// Thrust-aligned attitude: z_B ∥ a − g, heading yaw(t).
  Mat3 attitude(double t) const {
    const Vec3 z = (acceleration(t) - g_).normalized();
    const Vec3 x_c(std::cos(yaw(t)), std::sin(yaw(t)), 0.0);
    const Vec3 y = z.cross(x_c).normalized();
    Mat3 R;
    R << y.cross(z), y, z;
    return R;
  }
  double thrust(double t) const { return (acceleration(t) - g_).norm(); }
  /// Body rates from Rᵀ Ṙ, Ṙ by a 4th-order central difference (error ~1e-12 rad/s).
  Vec3 bodyRate(double t) const {
    const double h = 1e-3;
    const Mat3 Rdot = (-attitude(t + 2 * h) + 8.0 * attitude(t + h) - 8.0 * attitude(t - h) +
                       attitude(t - 2 * h)) /
                      (12.0 * h);
    const Mat3 W = attitude(t).transpose() * Rdot;
    return 0.5 * Vec3(W(2, 1) - W(1, 2), W(0, 2) - W(2, 0), W(1, 0) - W(0, 1));
  }

  /// Input held over [t, t + dt): the flat inputs at the midpoint.
  Input inputForStep(double t, double dt) const {
    return packInput(thrust(t + 0.5 * dt), bodyRate(t + 0.5 * dt));
  }

  /// Truth state after holding u for tau seconds from (p, v, R) (does not modify the oracle).
  void propagate(const Input& u, double tau, Vec3* p, Vec3* v, Mat3* R) const {
    static const double kNodes[6] = {-0.9324695142031521, -0.6612093864662645, -0.2386191860831969,
                                     0.2386191860831969,  0.6612093864662645,  0.9324695142031521};
    static const double kWeights[6] = {0.1713244923791704, 0.3607615730481386, 0.4679139345726910,
                                       0.4679139345726910, 0.3607615730481386, 0.1713244923791704};
    const double c = u[kIdxThrust];
    const Vec3 omega = u.segment<3>(kIdxOmega);
    auto rot = [&](double s) { return Mat3(R_ * quatExp(omega * s).toRotationMatrix()); };
    Vec3 dv = Vec3::Zero(), dp = Vec3::Zero();
    for (int i = 0; i < 6; ++i) {
      const double s = 0.5 * tau * (kNodes[i] + 1.0), w = 0.5 * tau * kWeights[i];
      const Vec3 a = rot(s) * Vec3(0.0, 0.0, c) + g_;
      dv += w * a;
      dp += w * (tau - s) * a;
    }
    *p = p_ + v_ * tau + dp;
    *v = v_ + dv;
    *R = rot(tau);
  }
  void advance(const Input& u, double dt) { propagate(u, dt, &p_, &v_, &R_); }

  /// Landmark in the camera frame for a body pose (p, R).
  Vec3 landmarkInCamera(const Vec3& p, const Mat3& R) const {
    const Mat3 R_bc = mount_.q_bc.toRotationMatrix();
    return (R * R_bc).transpose() * (landmark_w_ - p - R * mount_.p_cb_b);
  }
  Vec3 landmarkInCamera() const { return landmarkInCamera(p_, R_); }

  /// Model state consistent with the current truth (bearing quaternion: minimal rotation).
  State modelState() const {
    const Vec3 p_c = landmarkInCamera();
    return packState(v_, Quat(R_), bearingQuatFromVector(p_c), p_c.norm());
  }

  const Vec3& p() const { return p_; }
  const Vec3& v() const { return v_; }
  const Mat3& R() const { return R_; }

 private:
  CameraMount mount_;
  Vec3 g_;
  Vec3 landmark_w_;
  Vec3 p_, v_;
  Mat3 R_;
};

}  // namespace pcvpc::model::test
