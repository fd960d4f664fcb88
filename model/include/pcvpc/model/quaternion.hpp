#pragma once
/// @file
/// Quaternion helpers. Convention (DESIGN §2): Hamilton product, `q_ab` rotates a vector from frame
/// b to frame a (`v_a = q_ab ⊙ v_b`), stored (w, x, y, z) in messages and YAML.
/// Beware: Eigen::Quaterniond::coeffs() is (x, y, z, w); use toWxyz()/fromWxyz() at boundaries.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace pcvpc::model {

using Quat = Eigen::Quaterniond;
using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;

/// Quaternion from (w, x, y, z) storage (no normalisation).
inline Quat fromWxyz(const double* wxyz) { return Quat(wxyz[0], wxyz[1], wxyz[2], wxyz[3]); }
inline Quat fromWxyz(const Vec4& wxyz) { return Quat(wxyz[0], wxyz[1], wxyz[2], wxyz[3]); }
/// (w, x, y, z) storage of a quaternion.
inline void toWxyz(const Quat& q, double* wxyz) {
  wxyz[0] = q.w();
  wxyz[1] = q.x();
  wxyz[2] = q.y();
  wxyz[3] = q.z();
}
inline Vec4 toWxyz(const Quat& q) { return Vec4(q.w(), q.x(), q.y(), q.z()); }

/// Skew-symmetric matrix: skew(a) * b = a × b.
inline Mat3 skew(const Vec3& a) {
  Mat3 m;
  m << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return m;
}

/// Left-multiplication matrix in (w, x, y, z) order: toWxyz(p ⊗ q) = quatLeft(p) * toWxyz(q).
Mat4 quatLeft(const Quat& p);
/// Right-multiplication matrix in (w, x, y, z) order: toWxyz(p ⊗ q) = quatRight(q) * toWxyz(p).
Mat4 quatRight(const Quat& q);

/// Rotation matrix of the (not necessarily unit) quaternion in (w, x, y, z) storage, R(q) with
/// R(q) v = q ⊙ v when |q| = 1; for |q| != 1 this is the homogeneous form q v q* (scaled by |q|²).
Mat3 rotationHomogeneous(const Vec4& wxyz);
/// Derivative d(q v q*)/d(w, x, y, z) for a fixed vector v: 3×4, (w, x, y, z) columns.
Eigen::Matrix<double, 3, 4> rotateJacobian(const Vec4& wxyz, const Vec3& v);

/// Exponential map: quaternion of the rotation vector `theta` (axis * angle) [rad].
Quat quatExp(const Vec3& theta);
/// Logarithm: rotation vector (axis * angle, angle in [0, pi]) of a unit quaternion, sign-safe.
Vec3 quatLog(const Quat& q);
/// Rotation error vector of q relative to q_ref: 2·vec(q_ref⁻¹ ⊗ q) with the sign chosen so that
/// w ≥ 0 (q and -q give the same error). Small-angle equal to the rotation vector in the frame of
/// q_ref.
Vec3 quatErrorVector(const Quat& q, const Quat& q_ref);

/// Yaw (rotation about +z_W, ZYX Euler) of q_wb [rad], in (-pi, pi].
double yawOf(const Quat& q_wb);
/// Tilt of the body's thrust axis z_B from the world's vertical, acos(z_W · (q_wb z_B)) [deg], in
/// [0, 180]; q_wb need not be normalised.
double tiltDeg(const Quat& q_wb);
/// Roll, pitch, yaw (ZYX Euler) of q_wb [rad].
Vec3 eulerZyxOf(const Quat& q_wb);
/// q_wb from ZYX Euler angles roll, pitch, yaw [rad].
Quat fromEulerZyx(double roll, double pitch, double yaw);

}  // namespace pcvpc::model
