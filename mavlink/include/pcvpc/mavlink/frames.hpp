#pragma once
/// @file
/// Frames between the autopilot (PX4: world NED, body FRD) and the stack (DESIGN §2: W with z up,
/// B with x forward, y left, z up).
///
/// W's horizontal axes are x east, y north (ENU, REP 103, as MAVROS maps PX4): the autopilot's
/// heading reference (north) is W's +y, so a vehicle facing north has yaw +π/2 in HEADING and 0
/// in PX4's NED. The two changes of axes are rotations by π:
///
///     v_W = R_W_NED v_NED,  R_W_NED = [0 1 0; 1 0 0; 0 0 -1]   (about (1, 1, 0)/√2)
///     v_B = R_B_FRD v_FRD,  R_B_FRD = diag(1, -1, -1)           (about x)
///
/// both their own inverse. Attitude: q_wb = q_W_NED ⊗ q_ned_frd ⊗ q_FRD_B. A body rate or IMU
/// vector changes axes only (B and FRD are the same rigid body). Yaw: yaw_W = π/2 − yaw_NED.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace pcvpc::mavlink {

using Vec3 = Eigen::Vector3d;
using Quat = Eigen::Quaterniond;

/// q_W_NED: (0, 1/√2, 1/√2, 0).
Quat qWNed();
/// q_B_FRD: (0, 1, 0, 0).
Quat qBFrd();

/// A vector in NED → the same vector in W (and back: the map is its own inverse).
Vec3 nedToW(const Vec3& v_ned);
Vec3 wToNed(const Vec3& v_w);
/// A vector in FRD → B (and back).
Vec3 frdToB(const Vec3& v_frd);
Vec3 bToFrd(const Vec3& v_b);

/// Attitude of the body: q_ned_frd (FRD → NED, PX4's) → q_wb (B → W), and back. Both unit.
Quat attitudeToW(const Quat& q_ned_frd);
Quat attitudeToNed(const Quat& q_wb);

/// Yaw of B in W about +z_W, (−π, π] (HEADING's convention: the ZYX yaw of q_wb).
double yawW(const Quat& q_wb);

/// An angle wrapped into (−π, π].
double wrapPi(double a);

}  // namespace pcvpc::mavlink
