#pragma once
/// @file
/// Classical homogeneous-coordinate image dynamics of a point feature (Chaumette & Hutchinson
/// 2006), used only for the prediction comparison of the paper's Fig. 7. Feature s = (x, y) = (X/Z,
/// Y/Z) with depth Z in C; camera twist (v_c, ω_c) in C.

#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::model {

/// Interaction matrix L_s (2×6) with ṡ = L_s [v_c; ω_c] for a static point:
///   [ -1/Z   0   x/Z   xy     -(1+x²)   y ]
///   [  0   -1/Z  y/Z   1+y²   -xy      -x ]
Eigen::Matrix<double, 2, 6> pointInteractionMatrix(double x, double y, double Z);

/// Time derivative of the homogeneous state h = (x, y, Z) for a static point:
/// ṡ = L_s [v_c; ω_c], Ż = -v_z - ω_x y Z + ω_y x Z.
Vec3 homogeneousFeatureRate(const Vec3& h, const Vec3& v_c, const Vec3& omega_c);

/// One RK4 step of the homogeneous feature state with constant twist.
Vec3 homogeneousFeatureStep(const Vec3& h, const Vec3& v_c, const Vec3& omega_c, double dt);

}  // namespace pcvpc::model
