#pragma once
/// @file
/// Reference trajectories in the world frame (position, velocity, acceleration, heading over time),
/// used by the controller's reference generator (turned into (s*, d*, v*, q*)), by the simulator's
/// built-in scenarios (initial pose) and by evaluation (tracking error). No vehicle state inside.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "pcvpc/model/pcvpc_model.hpp"  // kGravity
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

/// Speed along a path of length L, from rest to rest: arc length, speed and tangential
/// acceleration over time.
class SpeedProfile {
 public:
  virtual ~SpeedProfile() = default;
  /// Time from rest at s = 0 to rest at s = L [s].
  virtual double duration() const = 0;
  /// Arc length s [m], speed [m/s] and tangential acceleration [m/s^2] at time t [s] (clamped).
  virtual void at(double t, double* s, double* v, double* a) const = 0;
};

/// Trapezoidal speed profile along a path of length L: rest → v_max → rest, accelerating over
/// `ramp_fraction` of L and decelerating over the same (cruise in between). The paper's.
class TrapezoidalProfile : public SpeedProfile {
 public:
  TrapezoidalProfile(double length_m, double v_max_mps, double ramp_fraction);
  double duration() const override { return duration_; }
  void at(double t, double* s, double* v, double* a) const override;
  double acceleration() const { return accel_; }

 private:
  double length_, v_max_, accel_, t_ramp_, t_cruise_, duration_;
};

/// What a thrust-limited profile may ask of the vehicle. The specific thrust a point mass needs
/// to follow the path at speed v with tangential acceleration a_t is
///     f = a_t T + v² κ + g e_z + k_d v T      (T tangent, κ = dT/ds, k_d linear drag / mass),
/// and its heading turns at ψ̇ = v dψ/ds. The body's thrust axis is f / |f|; a landmark in the
/// unit direction d (PathPoint::to_landmark) then lies at the elevation asin(d·f / |f|) above the
/// body's x–y plane, which a camera facing the landmark sees at s_y = tan(uptilt − elevation):
/// an elevation bound is the FOV bound s_min,y of the top of the image.
struct ThrustLimits {
  double thrust_max_m_s2 = 16.0;    ///< c_max of the vehicle [m/s²]
  double margin_m_s2 = 1.0;         ///< |f| ≤ c_max − margin [m/s²]
  double drag_per_s = 0.1;          ///< k_d [1/s]
  double yaw_rate_max_rad_s = 1.5;  ///< |ψ̇| bound [rad/s]
  double v_max_mps = 8.0;           ///< requested speed: a cap [m/s]
  double gravity_m_s2 = kGravity;
  /// Largest elevation of the landmark above the body's x–y plane, asin(d·f/|f|) ≤ this, where
  /// the path gives a landmark direction; π/2: no bound [rad].
  double landmark_elevation_max_rad = M_PI / 2.0;
  /// Tilt rate of the thrust axis, |d(f/|f|)/dt| ≤ this: the roll–pitch body rate the profile
  /// asks for (its norm bounds each of |ω_x|, |ω_y|); 0: none [rad/s].
  double tilt_rate_max_rad_s = 0.0;
};

/// Geometry of a path at arc length s, in the world frame.
struct PathPoint {
  Vec3 tangent = Vec3::UnitX();     ///< T = dp/ds (unit) [-]
  Vec3 curvature = Vec3::Zero();    ///< κ = d²p/ds² [1/m]
  double heading_per_m = 0.0;       ///< dψ/ds [rad/m]
  Vec3 to_landmark = Vec3::Zero();  ///< unit direction to the landmark faced; 0: none [-]
};

/// The minimum-time speed profile from rest to rest under ThrustLimits (|f| ≤ c_max − margin,
/// |ψ̇| ≤ ψ̇_max, v ≤ v_max, the landmark's elevation bound): on a grid of arc length, the speed
/// limit of each point (a_t = 0) bounds a forward pass with the largest feasible a_t and a backward
/// pass with the largest feasible deceleration; the profile is their minimum, with constant
/// acceleration between grid points (the classical time-optimal path-parametrisation result for a
/// point mass with a convex acceleration set: the minimum of the two passes is the fastest feasible
/// profile). The elevation bound holds at a_t = 0 in each point's speed limit: a profile's thrust
/// turns from accelerating to braking through a_t = 0, so every profile faster than that limit
/// passes an attitude with the landmark beyond the bound. Where the tangent points towards the
/// landmark it also bounds a_t (accelerating towards the landmark pitches the body towards it).
///
/// With a tilt-rate bound ω (ThrustLimits::tilt_rate_max_rad_s > 0) that profile's steps of a_t
/// (at rest, at the turn from accelerating to braking) would ask for an instant tilt. It is then
/// averaged over a window of W seconds in time,
///     v̄(t) = (s*(t) − s*(t − W)) / W,   ā(t) = (v*(t) − v*(t − W)) / W,
/// s̄ the window mean of s*: rest to rest, continuous acceleration, jerk ≤ (max a* − min a*) / W,
/// duration T* + W. W starts at (max a* − min a*) / (ω min |f*|), a step's tilt spread over W, and
/// grows until the averaged profile's sampled tilt rate is within ω; where averaging breaks a
/// thrust, heading-rate or elevation bound, the limits of the minimum-time profile are tightened
/// and it is averaged again. The averaged profile is feasible as sampled (every 1 ms) and at most
/// W slower than the minimum-time profile without the tilt bound, itself a lower bound of the
/// optimum with it. The path's curvature must be continuous (an arc, a circle): a curvature step
/// at speed is an instant tilt no speed profile avoids, and the constructor then throws.
class ThrustLimitedProfile : public SpeedProfile {
 public:
  /// Throws std::invalid_argument when the limits leave no feasible speed (c_max − margin ≤ g), or
  /// no averaging window meets the tilt-rate bound.
  ThrustLimitedProfile(double length_m, const std::function<PathPoint(double s)>& path,
                       const ThrustLimits& limits, int segments = 4000);
  double duration() const override;
  void at(double t, double* s, double* v, double* a) const override;
  double peakSpeed() const;
  /// The averaging window W of a tilt-rate bounded profile; 0 without the bound [s].
  double averagingWindow() const { return window_s_; }

  /// Sampling step of a tilt-rate bounded profile (and of its feasibility check) [s].
  static constexpr double kAveragedStep = 1e-3;

 private:
  std::vector<double> s_, v_, t_;  // minimum-time profile on the arc-length grid
  // Tilt-rate bounded: s, v, a every kAveragedStep from t = 0 (empty without the bound).
  std::vector<double> avg_s_, avg_v_, avg_a_;
  double window_s_ = 0.0;
};

/// Which speed profile a trajectory uses.
struct ProfileSpec {
  enum class Kind { kTrapezoid, kThrustLimited };
  Kind kind = Kind::kTrapezoid;
  ThrustLimits limits;  ///< thrust-limited only (limits.v_max_mps is overwritten by the path's)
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
  ProfileSpec profile;          ///< trapezoid (the paper's) or thrust-limited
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
  double passDuration() const { return profile_->duration(); }
  const SpeedProfile& profile() const { return *profile_; }

 private:
  ArcSpec spec_;
  std::shared_ptr<const SpeedProfile> profile_;  // one pass; passes alternate direction
};

/// Polyline through waypoints with one speed profile over the whole path length. A trapezoid
/// passes the corners at speed (use for gentle polylines or add waypoints); the thrust-limited
/// profile stops at each corner (its curvature is unbounded there).
struct WaypointSpec {
  std::vector<Vec3> points_w;  ///< at least two [m]
  double v_max_mps = 2.0;
  double ramp_fraction = 0.3;
  ProfileSpec profile;
  YawMode yaw_mode = YawMode::kTowardsPoint;
  Vec3 yaw_target_w{6.0, 0.0, 3.0};
  double fixed_yaw_rad = 0.0;
};

class WaypointTrajectory : public Trajectory {
 public:
  explicit WaypointTrajectory(const WaypointSpec& spec);
  TrajectorySample sample(double t) const override;
  double duration() const override { return profile_->duration(); }

 private:
  Vec3 positionAt(double s) const;  // on the polyline at arc length s
  WaypointSpec spec_;
  std::vector<double> cumulative_;  // arc length at each waypoint [m]
  std::shared_ptr<const SpeedProfile> profile_;
};

/// What a trajectory asks of the vehicle, sampled every `dt_s`: the largest specific thrust
/// |a + g e_z + k_d v| [m/s²] (k_d: drag_per_s) and heading rate |ψ̇| [rad/s].
struct TrajectoryDemand {
  double max_thrust_m_s2 = 0.0;
  double max_yaw_rate_rad_s = 0.0;
  double at_time_s = 0.0;  ///< where the thrust peaks [s]
};
TrajectoryDemand demandOf(const Trajectory& trajectory, double drag_per_s, double gravity_m_s2,
                          double dt_s = 0.005);

/// Heading that faces `target` from `p` (horizontal), [rad].
double yawTowards(const Vec3& p_w, const Vec3& target_w);

/// A trajectory flown on a scaled clock: path time s(τ) over the flown time τ [s], with rate
///     ṡ(τ) = min(1, rate0 + rate_dot τ)   for τ ≥ 0,   ṡ = rate0 before,
/// so a reference can start at a fraction of its schedule's speed and rise back to it at a
/// bounded acceleration (a resumed mission). Sampled by the chain rule on the trajectory's own
/// derivatives p'(s) = v(s), p''(s) = a(s):
///     v = p'(s) ṡ,   a = p''(s) ṡ² + p'(s) s̈,   ψ̇ = ψ'(s) ṡ.
struct TimeScale {
  double s0 = 0.0;        ///< path time at τ = 0 [s]
  double rate0 = 1.0;     ///< ṡ at τ = 0, in [0, 1]
  double rate_dot = 0.0;  ///< s̈ while ṡ < 1 [1/s]; 0 keeps ṡ = rate0

  /// τ at which ṡ reaches 1 (0 when it starts there; +inf when it never does) [s].
  double rampEnd() const;
  double pathTime(double tau) const;  ///< s(τ) [s]
  double rate(double tau) const;      ///< ṡ(τ)
  double rateDot(double tau) const;   ///< s̈(τ) [1/s]
  /// The same clock seen from τ = tau: a scale whose τ = 0 is this one's `tau`.
  TimeScale from(double tau) const;
  bool identity() const { return rate0 >= 1.0; }
};

/// The trajectory sampled at flown time τ on `scale`.
TrajectorySample sampleScaled(const Trajectory& trajectory, const TimeScale& scale, double tau);

}  // namespace pcvpc::model
