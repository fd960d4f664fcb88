// Reference trajectories: velocity, acceleration and heading rate are the time derivatives of
// position and heading (central differences), the arc stays on its circle, and the speed profile
// starts and ends at rest after covering the path length.

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "pcvpc/model/gate_course.hpp"
#include "pcvpc/model/mission.hpp"
#include "pcvpc/model/trajectory.hpp"

namespace pcvpc::model {
namespace {

double wrapPi(double a) { return std::atan2(std::sin(a), std::cos(a)); }

/// Checks derivative consistency at many interior times (away from the profile's kinks).
void expectDerivativesConsistent(const Trajectory& traj, double tol) {
  const double h = 1e-5;
  const int n = 400;
  for (int i = 1; i < n; ++i) {
    const double t = traj.duration() * i / n;
    const TrajectorySample s = traj.sample(t), sp = traj.sample(t + h), sm = traj.sample(t - h);
    // Skip samples straddling a discontinuity of the acceleration (trapezoid corners).
    if ((sp.a_w - sm.a_w).norm() > 1e-6) continue;
    EXPECT_LT(((sp.p_w - sm.p_w) / (2 * h) - s.v_w).norm(), tol) << "t=" << t;
    EXPECT_LT(((sp.v_w - sm.v_w) / (2 * h) - s.a_w).norm(), tol) << "t=" << t;
    EXPECT_NEAR(wrapPi(sp.yaw - sm.yaw) / (2 * h), s.yaw_rate, tol) << "t=" << t;
  }
}

TEST(Trajectory, TrapezoidalProfileCoversLengthAndStartsAndEndsAtRest) {
  const TrapezoidalProfile p(12.0, 3.0, 0.3);
  double s, v, a;
  p.at(0.0, &s, &v, &a);
  EXPECT_EQ(s, 0.0);
  EXPECT_EQ(v, 0.0);
  p.at(p.duration(), &s, &v, &a);
  EXPECT_NEAR(s, 12.0, 1e-12);
  EXPECT_NEAR(v, 0.0, 1e-12);
  p.at(0.5 * p.duration(), &s, &v, &a);
  EXPECT_NEAR(v, 3.0, 1e-12);
  EXPECT_NEAR(s, 6.0, 1e-9);  // symmetric profile
  // Speed is the derivative of arc length everywhere, continuous across the corners.
  for (int i = 1; i < 1000; ++i) {
    const double t = p.duration() * i / 1000.0, h = 1e-6;
    double s1, s2, v0, dummy;
    p.at(t + h, &s1, &dummy, &dummy);
    p.at(t - h, &s2, &dummy, &dummy);
    p.at(t, &dummy, &v0, &dummy);
    EXPECT_NEAR((s1 - s2) / (2 * h), v0, 1e-5);
  }
  EXPECT_THROW(TrapezoidalProfile(1.0, 1.0, 0.6), std::invalid_argument);
}

TEST(Trajectory, ArcDerivativesAndGeometryAreConsistentOverPasses) {
  ArcSpec spec;  // the defaults: the paper's quarter circle
  spec.v_max_mps = 8.0;
  spec.passes = 3;
  const ArcTrajectory arc(spec);
  expectDerivativesConsistent(arc, 2e-4);
  for (int i = 0; i <= 300; ++i) {
    const TrajectorySample s = arc.sample(arc.duration() * i / 300.0);
    EXPECT_NEAR((s.p_w - spec.centre_w).norm(), spec.radius_m, 1e-9);
    EXPECT_NEAR(s.v_w.dot(s.p_w - spec.centre_w), 0.0, 1e-9);  // tangential velocity
    EXPECT_NEAR(s.yaw, yawTowards(s.p_w, spec.yaw_target_w), 1e-12);
  }
  // Passes alternate: pass 1 ends where pass 2 starts, pass 2 ends at the start point.
  const double tp = arc.passDuration();
  const Vec3 start = spec.centre_w + spec.radius_m * Vec3(std::cos(spec.phi_start_rad),
                                                          std::sin(spec.phi_start_rad), 0);
  const Vec3 end = spec.centre_w +
                   spec.radius_m * Vec3(std::cos(spec.phi_end_rad), std::sin(spec.phi_end_rad), 0);
  EXPECT_LT((arc.sample(0).p_w - start).norm(), 1e-9);
  EXPECT_LT((arc.sample(tp).p_w - end).norm(), 1e-9);
  EXPECT_LT((arc.sample(2 * tp).p_w - start).norm(), 1e-9);
  EXPECT_LT((arc.sample(3 * tp).p_w - end).norm(), 1e-9);
  EXPECT_NEAR(arc.sample(0.5 * tp).v_w.norm(), 8.0, 1e-9);
}

TEST(Trajectory, FixedHeadingCircleIsOneFullTurnAtFixedYaw) {
  // The paper's fixed-heading circle as a mission: r = 4 m, centred 6 m in front of the landmark
  // at (6, 0, 3), a full turn from 180°, heading fixed at 0.
  MissionSpec m;
  m.type = "trajectory";
  m.arc.centre_l = Vec2(-6.0, 0.0);
  m.arc.radius_m = 4.0;
  m.arc.phi_start_rad = M_PI;
  m.arc.phi_end_rad = -M_PI;
  m.arc.heading = "fixed";
  m.speed_mps = 2.0;
  m.ramp_fraction = 0.15;
  const ArcSpec spec = arcSpec(m, Vec3(6.0, 0.0, 3.0));
  EXPECT_EQ(spec.centre_w, Vec3(0.0, 0.0, 3.0));
  EXPECT_EQ(spec.yaw_mode, YawMode::kFixed);
  const ArcTrajectory circle(spec);
  expectDerivativesConsistent(circle, 2e-4);
  EXPECT_LT((circle.sample(0).p_w - Vec3(-4, 0, 3)).norm(), 1e-9);
  EXPECT_LT((circle.sample(circle.duration()).p_w - Vec3(-4, 0, 3)).norm(), 1e-9);
  EXPECT_LT((circle.sample(0.5 * circle.duration()).p_w - Vec3(4, 0, 3)).norm(), 1e-6);
  EXPECT_EQ(circle.sample(1.0).yaw, 0.0);
  EXPECT_EQ(circle.sample(1.0).yaw_rate, 0.0);
}

/// Checks an orbit's reference against the circle's closed forms, sampled every 1 ms: at
/// every sample the vehicle is `r` from the landmark centre horizontally and `h` above it, its
/// velocity is the circle's tangent (horizontal, ⊥ to the radius, turning in `direction_sign`:
/// +1 anticlockwise seen from above), its heading is the direction to the landmark centre and
/// the heading rate the azimuth rate v / r of facing a centre; it starts and ends at rest at the
/// start azimuth, having swept `turns` · 360° of azimuth and a path length of 2π r · turns.
void expectOrbitGeometry(const Trajectory& orbit, const Vec3& landmark, double r, double h,
                         double start_rad, int turns, double direction_sign, double max_thrust,
                         double drag_per_s) {
  const Vec3 start = landmark + Vec3(r * std::cos(start_rad), r * std::sin(start_rad), h);
  const TrajectorySample s0 = orbit.sample(0.0), s1 = orbit.sample(orbit.duration());
  EXPECT_LT((s0.p_w - start).norm(), 1e-9);
  EXPECT_LT((s1.p_w - start).norm(), 1e-6);
  EXPECT_LT(s0.v_w.norm(), 1e-9);
  EXPECT_LT(s1.v_w.norm(), 1e-6);
  const double dt = 1e-3;
  const int n = static_cast<int>(std::ceil(orbit.duration() / dt));
  double swept = 0.0, length = 0.0, peak_thrust = 0.0;
  TrajectorySample prev = s0;
  for (int k = 0; k <= n; ++k) {
    const TrajectorySample s = orbit.sample(std::min(k * dt, orbit.duration()));
    const Vec3 rel = s.p_w - landmark;
    const Vec2 radial(rel.x(), rel.y());
    ASSERT_NEAR(radial.norm(), r, 1e-9) << "t=" << k * dt;
    ASSERT_NEAR(rel.z(), h, 1e-12);
    // Heading: the unit vector (cos ψ, sin ψ) is −radial / r (towards the centre, not away).
    EXPECT_NEAR(std::cos(s.yaw), -radial.x() / r, 1e-9);
    EXPECT_NEAR(std::sin(s.yaw), -radial.y() / r, 1e-9);
    // Velocity: horizontal, along the tangent, in the direction of travel.
    const double speed = s.v_w.norm();
    EXPECT_NEAR(s.v_w.z(), 0.0, 1e-12);
    EXPECT_NEAR(radial.dot(s.v_w.head<2>()), 0.0, 1e-9 * (1.0 + speed));
    const double l_z = radial.x() * s.v_w.y() - radial.y() * s.v_w.x();  // = ±r |v|
    EXPECT_NEAR(l_z, direction_sign * r * speed, 1e-9 * (1.0 + speed));
    EXPECT_NEAR(s.yaw_rate, direction_sign * speed / r, 1e-9);
    peak_thrust =
        std::max(peak_thrust, (s.a_w + Vec3(0.0, 0.0, kGravity) + drag_per_s * s.v_w).norm());
    if (k > 0) {
      const Vec3 p0 = prev.p_w - landmark;
      swept += wrapPi(std::atan2(rel.y(), rel.x()) - std::atan2(p0.y(), p0.x()));
      length += (s.p_w - prev.p_w).norm();
    }
    prev = s;
  }
  EXPECT_NEAR(swept, direction_sign * 2.0 * M_PI * turns, 1e-6);
  EXPECT_NEAR(length, 2.0 * M_PI * r * turns, 1e-6 * r * turns);
  // The thrust-limited profile: the specific thrust a point mass needs stays within the bound
  // (a few ‰ for the constant acceleration of each profile step).
  EXPECT_LE(peak_thrust, max_thrust * 1.005);
  EXPECT_GT(peak_thrust, 0.9 * max_thrust);  // and the profile uses it (not a crawl)
}

TEST(Trajectory, OrbitCirclesTheLandmarkCentreFacingItAndClosesAfterItsTurns) {
  const Vec3 landmark(6.0, -2.0, 3.0);
  MissionSpec m;
  m.type = "trajectory";
  m.trajectory = "orbit";
  m.speed_mps = 20.0;  // a cap above what the thrust allows on the circle
  m.speed_profile = "thrust_limited";
  m.thrust_margin_m_s2 = 3.0;
  m.reference_limits.yaw_rate_max_rad_s = 3.0;
  // The defaults: one clockwise turn from the −x_W side, 1.5 m above the centre.
  EXPECT_EQ(m.orbit_turns, 1);
  EXPECT_EQ(m.orbit_height_m, 1.5);
  m.orbit_radius_m = 5.0;
  auto orbit = makeTrajectory(m, landmark);
  ASSERT_NE(orbit, nullptr);
  expectOrbitGeometry(*orbit, landmark, 5.0, 1.5, M_PI, 1, -1.0, 13.0, 0.1);
  // On the circle the thrust bound sets the cruise speed: |v²/r e_r + g e_z + k_d v e_t| = c
  // (a_t = 0): (v²/r)² + (k_d v)² = c² − g², solved for v² by the quadratic formula.
  const double c2g2 = 13.0 * 13.0 - kGravity * kGravity, kd = 0.1, r = 5.0;
  const double w = 0.5 * r * r * (-kd * kd + std::sqrt(kd * kd * kd * kd + 4.0 * c2g2 / (r * r)));
  double cruise = 0.0;
  for (int k = 0; k <= 1000; ++k) {
    cruise = std::max(cruise, orbit->sample(orbit->duration() * k / 1000.0).v_w.norm());
  }
  EXPECT_NEAR(cruise, std::sqrt(w), 0.01 * std::sqrt(w));
  // Three anticlockwise turns from 30°, 2 m below the centre, slow enough to cruise at the cap.
  m.orbit_turns = 3;
  m.orbit_height_m = -2.0;
  m.orbit_radius_m = 8.0;
  m.orbit_start_rad = M_PI / 6.0;
  m.orbit_direction = "anticlockwise";
  m.speed_mps = 4.0;
  orbit = makeTrajectory(m, landmark);
  ASSERT_NE(orbit, nullptr);
  expectOrbitGeometry(*orbit, landmark, 8.0, -2.0, M_PI / 6.0, 3, 1.0, 13.0, 0.1);
  EXPECT_NEAR(orbit->sample(0.5 * orbit->duration()).v_w.norm(), 4.0, 1e-9);
}

// A scaled clock is checked against central differences of the scaled samples themselves
// (velocity = d/dτ position, acceleration = d/dτ velocity, heading rate = d/dτ heading), across
// the ramp and past its end, where it must be the trajectory on a shifted rate-1 clock.
TEST(Trajectory, ScaledClockSamplesAreTheChainRuleOfTheTrajectory) {
  ArcSpec spec;
  spec.v_max_mps = 8.0;
  spec.passes = 3;
  const ArcTrajectory arc(spec);
  const TimeScale scale{3.75, 0.6, 0.25};  // ṡ from 0.6 to 1 in 1.6 s
  ASSERT_NEAR(scale.rampEnd(), 1.6, 1e-12);
  const double h = 1e-5;
  for (double tau = -0.2; tau < 3.0; tau += 0.037) {
    const TrajectorySample s = sampleScaled(arc, scale, tau);
    const TrajectorySample a = sampleScaled(arc, scale, tau - h);
    const TrajectorySample b = sampleScaled(arc, scale, tau + h);
    EXPECT_LT(((b.p_w - a.p_w) / (2 * h) - s.v_w).norm(), 1e-5) << tau;
    EXPECT_LT(((b.v_w - a.v_w) / (2 * h) - s.a_w).norm(), 2e-4) << tau;
    EXPECT_NEAR((b.yaw - a.yaw) / (2 * h), s.yaw_rate, 1e-5) << tau;
    EXPECT_NEAR((scale.pathTime(tau + h) - scale.pathTime(tau - h)) / (2 * h), scale.rate(tau),
                1e-6)
        << tau;
  }
  // At τ = 0 the speed is the fraction rate0 of the schedule's; after the ramp the schedule's,
  // on the clock shifted by what the ramp gave up: (1 − ṡ₀)² / (2 s̈) = 0.32 s.
  EXPECT_NEAR(sampleScaled(arc, scale, 0.0).v_w.norm(), 0.6 * arc.sample(3.75).v_w.norm(), 1e-9);
  for (const double tau : {1.6, 2.0, 4.0}) {
    const double s = 3.75 + tau - 0.32;
    EXPECT_NEAR(scale.pathTime(tau), s, 1e-9) << tau;
    EXPECT_LT((sampleScaled(arc, scale, tau).v_w - arc.sample(s).v_w).norm(), 1e-9) << tau;
  }
  // Seen from a later τ, the same clock.
  const TimeScale later = scale.from(0.7);
  for (const double tau : {0.0, 0.5, 1.5})
    EXPECT_NEAR(later.pathTime(tau), scale.pathTime(0.7 + tau), 1e-12) << tau;
  // Rate 1 is the trajectory itself.
  EXPECT_LT((sampleScaled(arc, TimeScale{2.0, 1.0, 0.0}, 0.5).a_w - arc.sample(2.5).a_w).norm(),
            1e-12);
}

TEST(Trajectory, WaypointsAreVisitedInOrderWithConsistentDerivatives) {
  WaypointSpec spec;
  spec.points_w = {Vec3(0, 0, 2), Vec3(3, 0, 2), Vec3(3, 4, 3)};
  spec.v_max_mps = 2.0;
  const WaypointTrajectory traj(spec);
  expectDerivativesConsistent(traj, 2e-4);
  EXPECT_LT((traj.sample(0).p_w - spec.points_w[0]).norm(), 1e-12);
  EXPECT_LT((traj.sample(traj.duration()).p_w - spec.points_w[2]).norm(), 1e-9);
  double best = 1e9;  // passes the corner
  for (int i = 0; i <= 2000; ++i) {
    best =
        std::min(best, (traj.sample(traj.duration() * i / 2000.0).p_w - spec.points_w[1]).norm());
  }
  EXPECT_LT(best, 5e-3);
}

namespace thrust_limited {

// The paper's quarter circle as an arc spec with the given profile.
ArcSpec quarterCircle(double v_max, ProfileSpec::Kind kind, const ThrustLimits& limits) {
  ArcSpec spec;
  spec.v_max_mps = v_max;
  spec.profile.kind = kind;
  spec.profile.limits = limits;
  return spec;
}

ThrustLimits pointMass() {
  ThrustLimits l;
  l.thrust_max_m_s2 = 16.0;
  l.margin_m_s2 = 0.0;
  l.drag_per_s = 0.0;
  l.yaw_rate_max_rad_s = 100.0;  // no heading-rate limit
  return l;
}

TEST(ThrustLimitedProfile, QuarterCircleMeetsThePointMassBound) {
  // Rest to rest on the 8 m, 90° arc with |f| ≤ 16 m/s² and nothing else: the peak is the speed at
  // which the centripetal demand alone uses the thrust, v⁴/r² + g² = c² (10.06 m/s), and a pass
  // takes 2.086 s (our own forward/backward integration on a fine grid, DESIGN §10).
  const ThrustLimits l = pointMass();
  const ArcTrajectory arc(quarterCircle(30.0, ProfileSpec::Kind::kThrustLimited, l));
  const double v_lateral = std::sqrt(8.0 * std::sqrt(16.0 * 16.0 - 9.81 * 9.81));
  const auto& profile = dynamic_cast<const ThrustLimitedProfile&>(arc.profile());
  EXPECT_NEAR(profile.peakSpeed(), v_lateral, 1e-3);
  EXPECT_NEAR(v_lateral, 10.06, 0.005);
  EXPECT_NEAR(arc.passDuration(), 2.086, 0.005);
  // It never asks for more than the vehicle has.
  const TrajectoryDemand d = demandOf(arc, 0.0, 9.81, 1e-3);
  EXPECT_LE(d.max_thrust_m_s2, 16.0 + 0.01);
  EXPECT_GT(d.max_thrust_m_s2, 16.0 - 0.01);  // and uses it
  expectDerivativesConsistent(arc, 2e-3);
  double s, v, a;
  profile.at(0.0, &s, &v, &a);
  EXPECT_EQ(v, 0.0);
  profile.at(profile.duration(), &s, &v, &a);
  EXPECT_NEAR(s, 8.0 * M_PI / 2.0, 1e-9);
  EXPECT_NEAR(v, 0.0, 1e-9);
}

/// Largest elevation asin(d·f/|f|) of the landmark at `landmark` above the body plane of a
/// vehicle following `traj` (thrust axis f = a + g e_z + k_d v), sampled every 1 ms.
double maxLandmarkElevation(const Trajectory& traj, const Vec3& landmark, double drag) {
  double worst = -M_PI;
  for (double t = 0.0; t <= traj.duration(); t += 1e-3) {
    const TrajectorySample s = traj.sample(t);
    const Vec3 f = s.a_w + Vec3(0.0, 0.0, 9.81) + drag * s.v_w;
    worst = std::max(worst, std::asin((landmark - s.p_w).normalized().dot(f.normalized())));
  }
  return worst;
}

TEST(ThrustLimitedProfile, LandmarkElevationBoundCapsTheTurnAtTheFovSpeed) {
  // A level camera facing the landmark with the FOV bound s_min,y = −0.5 keeps it in view up to
  // an elevation of atan(0.5) above the body plane. On the quarter circle around it (at its
  // height) the turn pitches the body towards it by atan(v²/(r g)) at a_t = 0, so the profile
  // cruises at v² = r g tan(atan 0.5) (drag tilts the thrust sideways: |f| grows by the drag,
  // v_fov by < 0.3 %). Sampled from the trajectory, the elevation never passes the bound.
  ThrustLimits l;  // 16 m/s², margin 1, drag 0.1/s, heading rate 1.5 rad/s
  l.landmark_elevation_max_rad = std::atan(0.5);
  const ArcSpec spec = quarterCircle(30.0, ProfileSpec::Kind::kThrustLimited, l);
  const ArcTrajectory arc(spec);
  const auto& profile = dynamic_cast<const ThrustLimitedProfile&>(arc.profile());
  EXPECT_NEAR(profile.peakSpeed(), std::sqrt(8.0 * 9.81 * 0.5), 0.02);
  EXPECT_LE(maxLandmarkElevation(arc, spec.yaw_target_w, l.drag_per_s), std::atan(0.5) + 1e-3);
  EXPECT_GT(maxLandmarkElevation(arc, spec.yaw_target_w, l.drag_per_s), std::atan(0.5) - 1e-3);
  // Without the bound the same limits peak at 9.5 m/s with the landmark 37° above the body.
  ThrustLimits free = l;
  free.landmark_elevation_max_rad = M_PI / 2.0;
  const ArcTrajectory fast(quarterCircle(30.0, ProfileSpec::Kind::kThrustLimited, free));
  EXPECT_GT(maxLandmarkElevation(fast, spec.yaw_target_w, l.drag_per_s), std::atan(0.5) + 0.1);
  EXPECT_LT(fast.passDuration(), arc.passDuration());
  // The bound does not change the thrust limit: it is still met.
  EXPECT_LE(demandOf(arc, l.drag_per_s, 9.81, 1e-3).max_thrust_m_s2, 15.0 + 0.02);
  // 1.5 m above the landmark the landmark sits atan(1.5 / 8) below the horizon: more room.
  ArcSpec above = spec;
  above.centre_w.z() += 1.5;
  const ArcTrajectory high(above);
  EXPECT_GT(dynamic_cast<const ThrustLimitedProfile&>(high.profile()).peakSpeed(),
            profile.peakSpeed() + 0.5);
  EXPECT_LE(maxLandmarkElevation(high, spec.yaw_target_w, l.drag_per_s), std::atan(0.5) + 1e-3);
}

TEST(ThrustLimitedProfile, LandmarkElevationBoundLimitsAccelerationTowardsIt) {
  // Straight at the landmark: accelerating towards it pitches the body towards it by
  // atan(a_t / g), so a_t ≤ g tan(bound) (drag aside) while the thrust alone allows 11.3 m/s².
  ThrustLimits l;
  l.drag_per_s = 0.0;
  l.margin_m_s2 = 0.0;
  l.v_max_mps = 30.0;
  l.landmark_elevation_max_rad = std::atan(0.5);
  WaypointSpec spec;
  spec.points_w = {Vec3(-10.0, 0.0, 3.0), Vec3(-2.0, 0.0, 3.0)};
  spec.v_max_mps = 30.0;
  spec.profile.kind = ProfileSpec::Kind::kThrustLimited;
  spec.profile.limits = l;
  spec.yaw_target_w = Vec3(0.0, 0.0, 3.0);
  const WaypointTrajectory traj(spec);
  EXPECT_LE(maxLandmarkElevation(traj, spec.yaw_target_w, 0.0), std::atan(0.5) + 1e-3);
  double a_max = 0.0;
  for (double t = 0.0; t <= traj.duration(); t += 1e-3)
    a_max = std::max(a_max, traj.sample(t).a_w.x());
  EXPECT_NEAR(a_max, 9.81 * 0.5, 0.01);
  // Braking (pitching away from it) is not bounded: the thrust limit is, at sqrt(c² − g²).
  double a_min = 0.0;
  for (double t = 0.0; t <= traj.duration(); t += 1e-3)
    a_min = std::min(a_min, traj.sample(t).a_w.x());
  EXPECT_NEAR(a_min, -std::sqrt(16.0 * 16.0 - 9.81 * 9.81), 0.01);
}

TEST(ThrustLimitedProfile, NoFeasibleTrapezoidIsFaster) {
  // Every trapezoid (peak speed, ramp fraction on a grid) that keeps |f + drag| within the limits
  // takes at least as long as the thrust-limited profile under the same limits.
  ThrustLimits l;  // defaults: 16 m/s², margin 1, drag 0.1/s, heading rate 1.5 rad/s
  l.v_max_mps = 30.0;
  const ArcTrajectory fastest(quarterCircle(30.0, ProfileSpec::Kind::kThrustLimited, l));
  const TrajectoryDemand df = demandOf(fastest, l.drag_per_s, 9.81, 1e-3);
  EXPECT_LE(df.max_thrust_m_s2, 15.0 + 0.02);
  EXPECT_LE(df.max_yaw_rate_rad_s, 1.5 + 1e-6);
  int feasible = 0;
  for (double v = 4.0; v <= 11.0; v += 0.25) {
    for (double ramp = 0.05; ramp <= 0.5 + 1e-9; ramp += 0.05) {
      ArcSpec spec = quarterCircle(v, ProfileSpec::Kind::kTrapezoid, l);
      spec.ramp_fraction = ramp;
      const ArcTrajectory trap(spec);
      const TrajectoryDemand d = demandOf(trap, l.drag_per_s, 9.81, 2e-3);
      if (d.max_thrust_m_s2 > 15.0 || d.max_yaw_rate_rad_s > 1.5) continue;
      ++feasible;
      EXPECT_GE(trap.passDuration(), fastest.passDuration()) << "v " << v << " ramp " << ramp;
    }
  }
  EXPECT_GT(feasible, 20);
}

TEST(ThrustLimitedProfile, ThePapersTrapezoidPassesThrustLimitNearNineMetresPerSecond) {
  // At the end of the ramp the trapezoid asks tangential v²/(0.9 L) plus centripetal v²/r, with
  // gravity: 15.8, 16.9 and 18.2 m/s² at 9, 9.5 and 10 m/s (no drag).
  const double L = 8.0 * M_PI / 2.0;
  for (double v : {9.0, 9.5, 10.0}) {
    const ArcTrajectory trap(quarterCircle(v, ProfileSpec::Kind::kTrapezoid, pointMass()));
    const double expect =
        std::sqrt(std::pow(v * v / (0.9 * L), 2) + std::pow(v * v / 8.0, 2) + 9.81 * 9.81);
    EXPECT_NEAR(demandOf(trap, 0.0, 9.81, 1e-4).max_thrust_m_s2, expect, 2e-3) << v;
  }
  EXPECT_NEAR(
      demandOf(ArcTrajectory(quarterCircle(9.0, ProfileSpec::Kind::kTrapezoid, pointMass())), 0.0,
               9.81, 1e-4)
          .max_thrust_m_s2,
      15.8, 0.05);
}

TEST(ThrustLimitedProfile, CapsAtTheRequestedSpeedAndStopsAtPolylineCorners) {
  ThrustLimits l;
  const ArcTrajectory slow(quarterCircle(3.0, ProfileSpec::Kind::kThrustLimited, l));
  EXPECT_NEAR(dynamic_cast<const ThrustLimitedProfile&>(slow.profile()).peakSpeed(), 3.0, 1e-9);
  WaypointSpec w;
  w.points_w = {Vec3(0, 0, 3), Vec3(10, 0, 3), Vec3(10, 10, 3)};
  w.v_max_mps = 8.0;
  w.profile.kind = ProfileSpec::Kind::kThrustLimited;
  w.profile.limits = l;
  w.yaw_mode = YawMode::kFixed;
  const WaypointTrajectory poly(w);
  double v_corner = 1e9, v_peak = 0;
  for (int k = 0; k <= 4000; ++k) {
    const TrajectorySample s = poly.sample(poly.duration() * k / 4000.0);
    v_peak = std::max(v_peak, s.v_w.norm());
    if ((s.p_w - Vec3(10, 0, 3)).norm() < 0.05) v_corner = std::min(v_corner, s.v_w.norm());
  }
  EXPECT_LT(v_corner, 0.5);  // a right-angle corner cannot be taken at speed
  EXPECT_NEAR(v_peak, 8.0, 0.05);
  // On a straight line the limit is the thrust left after gravity and drag.
  EXPECT_LE(demandOf(poly, l.drag_per_s, 9.81, 1e-3).max_thrust_m_s2, 15.0 + 0.02);
  ThrustLimits weak = l;
  weak.thrust_max_m_s2 = 10.5;  // c_max − margin below g
  EXPECT_THROW(ArcTrajectory(quarterCircle(8.0, ProfileSpec::Kind::kThrustLimited, weak)),
               std::invalid_argument);
}

/// Largest tilt rate of the thrust axis of a vehicle that flies `traj`'s positions, from the
/// positions alone (sampled every h: v and a by central differences, f = a + g e_z + k_d v), and
/// the largest |f| on the way.
struct FlownDemand {
  double tilt_rate = 0.0;
  double thrust = 0.0;
};
FlownDemand flownDemand(const Trajectory& traj, double drag, double h = 1e-3) {
  FlownDemand d;
  Vec3 z_prev = Vec3::UnitZ();
  for (double t = 0.0; t <= traj.duration(); t += h) {
    const Vec3 p0 = traj.sample(t - h).p_w, p1 = traj.sample(t).p_w, p2 = traj.sample(t + h).p_w;
    const Vec3 v = (p2 - p0) / (2.0 * h), a = (p2 - 2.0 * p1 + p0) / (h * h);
    const Vec3 f = a + Vec3(0.0, 0.0, 9.81) + drag * v;
    const Vec3 z = f.normalized();
    if (t > 0.0) d.tilt_rate = std::max(d.tilt_rate, std::acos(std::min(1.0, z.dot(z_prev))) / h);
    d.thrust = std::max(d.thrust, f.norm());
    z_prev = z;
  }
  return d;
}

TEST(ThrustLimitedProfile, TiltRateBoundHoldsForTheFlownPositions) {
  // The fastest-arc experiment's headline reference (3 passes, |f| ≤ 16 − 1.6 = 14.4 m/s², 0.8
  // under the collective the controller commands; drag, heading-rate bound) with the roll–pitch
  // rate the OCP allows, 3 rad/s. Judged from the positions alone.
  ThrustLimits l;
  l.margin_m_s2 = 1.6;
  l.tilt_rate_max_rad_s = 3.0;
  ArcSpec spec = quarterCircle(30.0, ProfileSpec::Kind::kThrustLimited, l);
  spec.passes = 3;
  const ArcTrajectory bounded(spec);
  const FlownDemand d = flownDemand(bounded, l.drag_per_s);
  EXPECT_LE(d.tilt_rate, 3.0 * 1.01);
  EXPECT_GT(d.tilt_rate, 3.0 * 0.9);  // and it uses the bound
  EXPECT_LE(d.thrust, 16.0 - 1.6 + 0.02);
  // Without the bound the same profile steps its acceleration: an instant tilt.
  spec.profile.limits.tilt_rate_max_rad_s = 0.0;
  const ArcTrajectory unbounded(spec);
  EXPECT_GT(flownDemand(unbounded, l.drag_per_s).tilt_rate, 30.0);
  // It covers the arc from rest to rest with a continuous acceleration, no faster than the
  // minimum-time profile without the bound and at most one averaging window slower than it.
  const auto& p = dynamic_cast<const ThrustLimitedProfile&>(bounded.profile());
  double s, v, a;
  p.at(0.0, &s, &v, &a);
  EXPECT_EQ(v, 0.0);
  EXPECT_NEAR(a, 0.0, 1e-9);
  p.at(p.duration(), &s, &v, &a);
  EXPECT_NEAR(s, 8.0 * M_PI / 2.0, 1e-6);
  EXPECT_NEAR(v, 0.0, 1e-6);
  EXPECT_NEAR(a, 0.0, 1e-6);
  double a_prev = 0.0, jump = 0.0;
  for (double t = 0.0; t <= p.duration(); t += 1e-4) {
    p.at(t, &s, &v, &a);
    jump = std::max(jump, std::abs(a - a_prev));
    a_prev = a;
  }
  EXPECT_LT(jump, 0.01);  // m/s² per 0.1 ms: no step
  EXPECT_GT(bounded.passDuration(), unbounded.passDuration());
  EXPECT_LE(bounded.passDuration(), unbounded.passDuration() + p.averagingWindow() + 1e-3);
  std::cout << "tilt-rate bounded pass " << bounded.passDuration() << " s (window "
            << p.averagingWindow() << " s), thrust only " << unbounded.passDuration() << " s\n";
}

TEST(ThrustLimitedProfile, TiltRateBoundRefusesAPolylineCorner) {
  // A corner turns the thrust axis at once whatever the speed profile: no window meets a bound.
  WaypointSpec w;
  w.points_w = {Vec3(0, 0, 3), Vec3(10, 0, 3), Vec3(10, 10, 3)};
  w.v_max_mps = 8.0;
  w.profile.kind = ProfileSpec::Kind::kThrustLimited;
  w.profile.limits.tilt_rate_max_rad_s = 3.0;
  w.yaw_mode = YawMode::kFixed;
  EXPECT_THROW(WaypointTrajectory{w}, std::invalid_argument);
  w.points_w.pop_back();  // a straight line is fine
  const WaypointTrajectory line(w);
  EXPECT_LE(flownDemand(line, w.profile.limits.drag_per_s).tilt_rate, 3.0 * 1.01);
  // The gate course's C¹ Hermite path steps its curvature at each knot: an instant tilt at speed
  // that only a near stop would avoid.
  GateCourseSpec g;
  g.start_w = Vec3(-7.0, -3.5, 3.0);
  g.gate_centres_w = {Vec3(6.0, 0.0, 2.5), Vec3(14.0, 0.0, 3.5)};
  g.gate_normals_w = {Vec3(0.866, 0.5, 0.0), Vec3(0.866, -0.5, 0.0)};
  g.v_max_mps = 6.0;
  g.profile.kind = ProfileSpec::Kind::kThrustLimited;
  g.profile.limits.tilt_rate_max_rad_s = 3.0;
  EXPECT_THROW(GateCourseTrajectory{g}, std::invalid_argument);
}

}  // namespace thrust_limited

TEST(GateCourse, PassesEachGateAlongItsNormalWithinTheThrustLimitsFromRestToRest) {
  // Two gates 8 m apart, yawed +30° and −30°, 1 m apart in height.
  GateCourseSpec spec;
  spec.start_w = Vec3(-7.0, -3.5, 3.0);
  spec.gate_centres_w = {Vec3(6.0, 0.0, 2.5), Vec3(14.0, 0.0, 3.5)};
  const double a = 30.0 * M_PI / 180.0;
  spec.gate_normals_w = {Vec3(std::cos(a), std::sin(a), 0.0), Vec3(std::cos(a), -std::sin(a), 0.0)};
  spec.v_max_mps = 6.0;
  spec.profile.kind = ProfileSpec::Kind::kThrustLimited;
  spec.profile.limits.margin_m_s2 = 4.0;
  const GateCourseTrajectory course(spec);
  // From rest at the start to rest past the last gate.
  EXPECT_LT((course.sample(0.0).p_w - spec.start_w).norm(), 1e-9);
  EXPECT_LT(course.sample(0.0).v_w.norm(), 1e-9);
  const TrajectorySample end = course.sample(course.duration());
  EXPECT_LT((end.p_w - (spec.gate_centres_w[1] + spec.exit_m * spec.gate_normals_w[1])).norm(),
            1e-6);
  EXPECT_LT(end.v_w.norm(), 1e-6);
  // Through each opening's centre, along its normal, in order.
  double t_prev = 0.0;
  for (std::size_t i = 0; i < 2; ++i) {
    const double t = course.gateTime(i);
    EXPECT_GT(t, t_prev);
    t_prev = t;
    const TrajectorySample s = course.sample(t);
    EXPECT_LT((s.p_w - spec.gate_centres_w[i]).norm(), 1e-3) << i;
    EXPECT_GT(s.v_w.normalized().dot(spec.gate_normals_w[i]), 1.0 - 1e-6) << i;
    EXPECT_GT(s.v_w.norm(), 1.0) << i;  // flown through, not stopped at
  }
  // Velocity, acceleration and heading rate are the derivatives of position, velocity and heading
  // (finite differences; samples straddling a step of the profile's piecewise-constant
  // tangential acceleration skipped).
  const double h = 1e-4;
  int checked = 0;
  for (int i = 1; i < 500; ++i) {
    const double t = course.duration() * i / 500.0;
    const TrajectorySample c = course.sample(t), p = course.sample(t + h), m = course.sample(t - h);
    if ((p.a_w - m.a_w).norm() > 0.05) continue;
    ++checked;
    EXPECT_LT(((p.p_w - m.p_w) / (2 * h) - c.v_w).norm(), 2e-3) << t;
    EXPECT_LT(((p.v_w - m.v_w) / (2 * h) - c.a_w).norm(), 2e-2) << t;
    EXPECT_NEAR(wrapPi(p.yaw - m.yaw) / (2 * h), c.yaw_rate, 2e-2) << t;
  }
  EXPECT_GT(checked, 300);
  // What it asks of the vehicle stays within c_max − margin and the heading-rate bound.
  const TrajectoryDemand d = demandOf(course, spec.profile.limits.drag_per_s, kGravity, 1e-3);
  EXPECT_LE(d.max_thrust_m_s2,
            spec.profile.limits.thrust_max_m_s2 - spec.profile.limits.margin_m_s2 + 0.05);
  EXPECT_LE(d.max_yaw_rate_rad_s, spec.profile.limits.yaw_rate_max_rad_s + 0.05);
}

}  // namespace
}  // namespace pcvpc::model
