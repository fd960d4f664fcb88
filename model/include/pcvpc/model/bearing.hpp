#pragma once
/// @file
/// Bearing-vector parametrisation of the paper §II-B (after Bloesch et al.): a landmark direction
/// is the unit vector n = q_cl ⊙ e_z, with tangent basis N = [q_cl ⊙ e_x, q_cl ⊙ e_y].

#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::model {

/// n(q) = q ⊙ e_z, eq. (1): unit bearing in the camera frame.
Vec3 bearingOf(const Quat& q_cl);
/// N(q) = [q ⊙ e_x, q ⊙ e_y], eq. (2): 3×2 basis of the tangent plane at n(q).
Eigen::Matrix<double, 3, 2> tangentBasisOf(const Quat& q_cl);
/// The paper's θ(a, b) = arccos(bᵀa) (b × a)/|b × a|: rotation vector taking unit b onto unit a
/// (zero when a = b; for a = -b an arbitrary perpendicular axis with angle pi).
Vec3 angleAxisBetween(const Vec3& a, const Vec3& b);
/// Minimal-rotation bearing quaternion with q ⊙ e_z = p / |p| (built with θ(p/|p|, e_z)).
Quat bearingQuatFromVector(const Vec3& p_c);
/// [p]_z = (p_x / p_z, p_y / p_z): normalised image coordinates of a direction (not pixels).
Vec2 homogeneous(const Vec3& p_c);
/// Jacobian of [p]_z with respect to p (2×3).
Eigen::Matrix<double, 2, 3> homogeneousJacobian(const Vec3& p_c);
/// Bearing quaternion from normalised image coordinates s = (x, y), i.e.
/// bearingQuatFromVector((x, y, 1)).
Quat bearingQuatFromImage(const Vec2& s);

}  // namespace pcvpc::model
