#pragma once
/// @file
/// Reference trajectories in the world frame (position, velocity, acceleration, heading over time),
/// used by the controller's reference generator (turned into (s*, d*, v*, q*)), by the simulator's
/// built-in scenarios (initial pose) and by evaluation (tracking error). No vehicle state inside.

#include <memory>
#include <string>
#include <vector>

#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::model {

/// One sample of a reference trajectory.
struct TrajectorySample {
  Vec3 p_w = Vec3::Zero();  ///< position [m]
  Vec3 v_w = Vec3::Zero();  ///< velocity [m/s]
  Vec3 a_w = Vec3::Zero();  ///< acceleration [m/s^2]
  double yaw = 0.0;         ///< heading [rad]
  double yaw_rate = 0.0;    ///< heading rate [rad/s]
};

class Trajectory {
 public:
  virtual ~Trajectory() = default;
  /// Sample at time t [s] since the trajectory start; clamps to [0, duration()].
  virtual TrajectorySample sample(double t) const = 0;
  /// Total duration [s].
  virtual double duration() const = 0;
};

/// How the reference heading is chosen along a trajectory.
enum class YawMode {
  kTowardsPoint,  ///< face a fixed point (the arc centre / the landmark)
  kFixed,         ///< constant yaw
};

/// Trapezoidal speed profile along a path of length L: rest → v_max → rest, accelerating over
/// `ramp_fraction` of L and decelerating over the same (cruise in between).
class TrapezoidalProfile {
 public:
  TrapezoidalProfile(double length_m, double v_max_mps, double ramp_fraction);
  double duration() const { return duration_; }
  /// Arc length s [m], speed [m/s] and tangential acceleration [m/s^2] at time t [s].
  void at(double t, double* s, double* v, double* a) const;
  double acceleration() const { return accel_; }

 private:
  double length_, v_max_, accel_, t_ramp_, t_cruise_, duration_;
};

/// Horizontal circular arc from angle phi_start to phi_end (about +z_W, angle of the position
/// relative to the centre, [rad]) at the centre's altitude, with a trapezoidal speed profile per
/// pass; passes alternate direction (1: start→end, 2: end→start, 3: start→end, ...).
struct ArcSpec {
  Vec3 centre_w{6.0, 0.0, 3.0};        ///< arc centre [m]
  double radius_m = 8.0;               ///< [m]
  double phi_start_rad = 0.75 * M_PI;  ///< 135°: the paper's quarter circle in front of the gate
  double phi_end_rad = 1.25 * M_PI;    ///< 225°
  double v_max_mps = 8.0;              ///< peak speed [m/s]
  double ramp_fraction = 0.45;  ///< fraction of the arc used for each of speed-up and slow-down
  int passes = 1;               ///< number of passes
  YawMode yaw_mode = YawMode::kTowardsPoint;
  Vec3 yaw_target_w{6.0, 0.0, 3.0};  ///< point faced in kTowardsPoint [m]
  double fixed_yaw_rad = 0.0;        ///< heading in kFixed [rad]
};

class ArcTrajectory : public Trajectory {
 public:
  explicit ArcTrajectory(const ArcSpec& spec);
  TrajectorySample sample(double t) const override;
  double duration() const override;
  const ArcSpec& spec() const { return spec_; }
  double passDuration() const { return profile_.duration(); }

 private:
  ArcSpec spec_;
  TrapezoidalProfile profile_;
};

/// Polyline through waypoints with one trapezoidal speed profile over the whole path length
/// (corners are passed at speed: use for gentle polylines or add waypoints).
struct WaypointSpec {
  std::vector<Vec3> points_w;  ///< at least two [m]
  double v_max_mps = 2.0;
  double ramp_fraction = 0.3;
  YawMode yaw_mode = YawMode::kTowardsPoint;
  Vec3 yaw_target_w{6.0, 0.0, 3.0};
  double fixed_yaw_rad = 0.0;
};

class WaypointTrajectory : public Trajectory {
 public:
  explicit WaypointTrajectory(const WaypointSpec& spec);
  TrajectorySample sample(double t) const override;
  double duration() const override { return profile_.duration(); }

 private:
  WaypointSpec spec_;
  std::vector<double> cumulative_;  // arc length at each waypoint [m]
  TrapezoidalProfile profile_;
};

/// Heading that faces `target` from `p` (horizontal), [rad].
double yawTowards(const Vec3& p_w, const Vec3& target_w);

}  // namespace pcvpc::model
