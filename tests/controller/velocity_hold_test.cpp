// The controller's failsafe law (velocity_hold.hpp) against independent oracles: the point-mass
// stopping distance v²/(2a) + a/(2k²) of a saturated proportional brake, the geometry of the
// thrust vector (tilt, vertical component, ZYX heading), the attitude error shrinking under the
// commanded rates, and the phase sequence brake → hover → descend → landed on injected time.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "pcvpc/controller/velocity_hold.hpp"

namespace pcvpc::controller {
namespace {

using model::Quat;

constexpr std::int64_t kT0 = 1'700'000'000'000'000;  // a CLOCK_REALTIME-like origin [us]
constexpr double kDeg = M_PI / 180.0;

double tiltDeg(const Vec3& f_w) { return std::acos(f_w.z() / f_w.norm()) / kDeg; }

/// Angle of the rotation between two attitudes [rad].
double angleBetween(const Quat& a, const Quat& b) { return a.angularDistance(b); }

TEST(VelocityHold, BrakesAtLeastThreeMetresPerSecondSquaredWithinTheTiltAndThrustBounds) {
  const FailsafeParams fp;
  const OcpParams ocp;
  const VelocityHold hold(fp, ocp);
  const double yaw = 0.3;
  const Quat level(Eigen::AngleAxisd(yaw, Vec3::UnitZ()));
  for (const Vec3& v : {Vec3(8.0, 0.0, 0.0), Vec3(-5.0, 6.0, 0.0), Vec3(0.0, -10.0, 0.0)}) {
    const HoldSetpoint s = hold.law(Vec3::Zero(), yaw, v, level);
    ASSERT_TRUE(s.u.allFinite());
    const Vec2 a_h = s.a_w.head<2>();
    // Opposite to the velocity, at the brake deceleration (≥ 3 m/s²), altitude kept: a_z = 0.
    EXPECT_GE(a_h.norm(), 3.0) << v.transpose();
    EXPECT_NEAR(a_h.norm(), fp.brake_decel_m_s2, 1e-9) << v.transpose();
    EXPECT_NEAR(a_h.normalized().dot(v.head<2>().normalized()), -1.0, 1e-12);
    EXPECT_NEAR(s.a_w.z(), 0.0, 1e-12);
    EXPECT_LE(tiltDeg(s.f_w), fp.brake_max_tilt_deg + 1e-9);
    // c = |f_w| = √(g² + a²) here, inside [c_min, c_max − reserve].
    EXPECT_NEAR(s.u[0], std::hypot(model::kGravity, fp.brake_decel_m_s2), 1e-9);
    EXPECT_GE(s.u[0], ocp.thrust_min_m_s2);
    EXPECT_LE(s.u[0], ocp.collectiveMax());
    // The desired thrust axis is f_w's, the heading the held one.
    EXPECT_NEAR((s.q_d * Vec3::UnitZ() - s.f_w.normalized()).norm(), 0.0, 1e-12);
    EXPECT_NEAR(model::yawOf(s.q_d), yaw, 1e-12);
  }
  EXPECT_NEAR(hold.brakeDecel(), fp.brake_decel_m_s2, 1e-12);
}

TEST(VelocityHold, TheTiltBoundShortensTheHorizontalPartAndKeepsTheVertical) {
  FailsafeParams fp;
  fp.brake_decel_m_s2 = 12.0;    // more than 20° of tilt can give at g
  fp.brake_max_tilt_deg = 20.0;  // g tan 20° = 3.57 m/s²
  const OcpParams ocp;
  const VelocityHold hold(fp, ocp);
  const HoldSetpoint s = hold.law(Vec3::Zero(), 0.0, Vec3(9.0, 0.0, 0.0), Quat::Identity());
  EXPECT_NEAR(s.f_w.z(), model::kGravity, 1e-12);  // vertical kept
  EXPECT_NEAR(tiltDeg(s.f_w), 20.0, 1e-9);
  EXPECT_NEAR(-s.a_w.x(), model::kGravity * std::tan(20.0 * kDeg), 1e-9);
  EXPECT_NEAR(hold.brakeDecel(), model::kGravity * std::tan(20.0 * kDeg), 1e-12);
  // With the thrust bound the binding one: √(c_max'² − g²).
  OcpParams weak = ocp;
  weak.thrust_max_m_s2 = 11.0;  // c_max' = 10.2
  fp.brake_max_tilt_deg = 60.0;
  const VelocityHold weak_hold(fp, weak);
  const HoldSetpoint w = weak_hold.law(Vec3::Zero(), 0.0, Vec3(9.0, 0.0, 0.0), Quat::Identity());
  EXPECT_NEAR(w.f_w.z(), model::kGravity, 1e-12);
  EXPECT_NEAR(w.u[0], weak.collectiveMax(), 1e-9);
  EXPECT_NEAR(-w.a_w.x(), std::sqrt(10.2 * 10.2 - model::kGravity * model::kGravity), 1e-9);
}

TEST(VelocityHold, CommandsStayFiniteAndWithinBoundsForAnyEstimate) {
  const FailsafeParams fp;
  const OcpParams ocp;
  const VelocityHold hold(fp, ocp);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> vel(-40.0, 40.0), unit(-1.0, 1.0), ang(-M_PI, M_PI);
  for (int i = 0; i < 2000; ++i) {
    const Vec3 v(vel(rng), vel(rng), vel(rng));
    const Quat q = Quat(Eigen::Vector4d(unit(rng), unit(rng), unit(rng), unit(rng))).normalized();
    const Vec3 v_sp(0.0, 0.0, i % 2 == 0 ? 0.0 : -fp.descent_mps);
    const HoldSetpoint s = hold.law(v_sp, ang(rng), v, q);
    ASSERT_TRUE(s.u.allFinite()) << i;
    EXPECT_GE(s.u[0], ocp.thrust_min_m_s2 - 1e-9) << i;
    EXPECT_LE(s.u[0], ocp.collectiveMax() + 1e-9) << i;
    EXPECT_LE(tiltDeg(s.f_w), fp.brake_max_tilt_deg + 1e-9) << i;
    EXPECT_LE(s.a_w.head<2>().norm(), fp.brake_decel_m_s2 + 1e-9) << i;
    for (int k = 0; k < 3; ++k) EXPECT_LE(std::abs(s.u[1 + k]), ocp.omega_max_rad_s[k]) << i;
  }
}

TEST(VelocityHold, RatesTurnTheBodyTowardsTheDesiredAttitudeAndHoldTheHeading) {
  const FailsafeParams fp;
  const OcpParams ocp;
  const VelocityHold hold(fp, ocp);
  // Rolled, pitched and yawed 0.2 rad off the held heading, moving: integrating the commanded
  // rates (q ← q ⊗ exp(ω dt), body rates on the right, DESIGN §4) closes the attitude error.
  const double yaw = -0.4;
  Quat q = model::fromEulerZyx(0.5, -0.3, yaw + 0.2);
  const Vec3 v(3.0, -2.0, 0.5);
  const HoldSetpoint s0 = hold.law(Vec3::Zero(), yaw, v, q);
  EXPECT_LT(s0.u[3], 0.0);  // yaw back towards the held heading
  const double e0 = angleBetween(q, s0.q_d);
  // 2 s at 100 Hz, velocity frozen (the desired attitude fixed): the slowest axis, yaw at
  // K_z = 3 1/s, decays as e^{−3 t} to 0.25 % of its error.
  for (int k = 0; k < 200; ++k) {
    const HoldSetpoint s = hold.law(Vec3::Zero(), yaw, v, q);
    q = (q * model::quatExp(0.01 * s.u.tail<3>())).normalized();
  }
  const double e1 = angleBetween(q, s0.q_d);
  EXPECT_LT(e1, 0.01 * e0) << e0 << " -> " << e1;
  EXPECT_NEAR(model::yawOf(q), yaw, 1e-3);
  // Upside down: the rates saturate at the bounds, still finite.
  const HoldSetpoint flip =
      hold.law(Vec3::Zero(), 0.0, v, Quat(Eigen::AngleAxisd(3.0, Vec3::UnitX())));
  ASSERT_TRUE(flip.u.allFinite());
  EXPECT_NEAR(std::abs(flip.u[1]), ocp.omega_max_rad_s.x(), 1e-12);
}

/// A point mass flying the law's acceleration with the attitude it asks for (ideal attitude
/// loop), from v0 along x at 100 Hz, until the hold leaves kBrake; returns the distance flown.
struct PointMassRun {
  double distance_m = 0.0;
  double brake_s = 0.0;
  double max_altitude_error_m = 0.0;
};

PointMassRun brakeOnPointMass(VelocityHold* hold, double v0) {
  Vec3 p = Vec3::Zero(), v(v0, 0.0, 0.0);
  std::int64_t t = kT0;
  hold->engage(t, v, Quat::Identity());
  PointMassRun r;
  Quat q = Quat::Identity();
  while (hold->phase() == HoldPhase::kBrake && t < kT0 + 20'000'000) {
    const HoldSetpoint s = hold->law(hold->velocitySetpoint(), hold->heldYaw(), v, q);
    const double dt = 0.01;
    p += v * dt + 0.5 * s.a_w * dt * dt;
    v += s.a_w * dt;
    q = s.q_d;
    t += 10000;
    r.max_altitude_error_m = std::max(r.max_altitude_error_m, std::abs(p.z()));
    hold->update(t, v, q);
  }
  r.distance_m = p.x();
  r.brake_s = 1e-6 * static_cast<double>(t - kT0);
  return r;
}

TEST(VelocityHold, StopsWithinTheSaturatedProportionalBrakesDistance) {
  const FailsafeParams fp;
  VelocityHold hold(fp, OcpParams());
  const double v0 = 8.0, a = fp.brake_decel_m_s2, k = fp.velocity_gain_1_s;
  const PointMassRun r = brakeOnPointMass(&hold, v0);
  // Oracle: constant deceleration a down to v1 = a/k, then v = v1 e^{−k t}: the distance to the
  // stop-speed threshold is (v0² − v1²)/(2a) + (v1 − v_stop)/k.
  const double v1 = a / k;
  const double oracle = (v0 * v0 - v1 * v1) / (2.0 * a) + (v1 - fp.stop_speed_mps) / k;
  EXPECT_NEAR(r.distance_m, oracle, 0.1);
  EXPECT_LE(r.distance_m, v0 * v0 / (2.0 * 3.0));  // never softer than 3 m/s²
  EXPECT_LT(r.max_altitude_error_m, 1e-9);         // a_z = 0 all along
  EXPECT_EQ(hold.phase(), HoldPhase::kHover);
}

TEST(VelocityHold, PhasesAdvanceBrakeHoverDescendLandedOnInjectedTime) {
  const FailsafeParams fp;
  const OcpParams ocp;
  VelocityHold hold(fp, ocp);
  EXPECT_FALSE(hold.engaged());
  std::int64_t t = kT0;
  const Quat q = Quat::Identity();
  hold.engage(t, Vec3(6.0, 0.0, 0.0), q);
  EXPECT_EQ(hold.phase(), HoldPhase::kBrake);
  EXPECT_FALSE(hold.landingCommitted());
  hold.update(t += 10000, Vec3(2.0, 0.0, 0.0), q);
  EXPECT_EQ(hold.phase(), HoldPhase::kBrake);
  hold.update(t += 10000, Vec3(0.1, 0.1, 0.0), q);  // 0.14 m/s ≤ stop_speed_mps
  EXPECT_EQ(hold.phase(), HoldPhase::kHover);
  const std::int64_t hover_from = t;
  EXPECT_TRUE(hold.velocitySetpoint().isZero());
  while (t + 10000 < hover_from + std::llround(fp.hover_s * 1e6)) {
    hold.update(t += 10000, Vec3::Zero(), q);
    ASSERT_EQ(hold.phase(), HoldPhase::kHover) << (t - hover_from);
  }
  hold.update(t = hover_from + std::llround(fp.hover_s * 1e6), Vec3::Zero(), q);
  EXPECT_EQ(hold.phase(), HoldPhase::kDescend);
  EXPECT_TRUE(hold.landingCommitted());
  EXPECT_NEAR(hold.velocitySetpoint().z(), -fp.descent_mps, 1e-12);
  const std::int64_t descend_from = t;
  // Descending: more thrust taken off than hover, rotors not idle; in the air at −descent_mps for
  // 10 s it never lands.
  EXPECT_LT(hold.update(t += 10000, Vec3::Zero(), q)[0], model::kGravity);
  for (int i = 0; i < 1000; ++i) {
    hold.update(t += 10000, Vec3(0.0, 0.0, -fp.descent_mps), q);
    ASSERT_EQ(hold.phase(), HoldPhase::kDescend) << i;
  }
  // On the ground the vertical speed is 0: landed after landed_time_s.
  const std::int64_t ground_from = t + 10000;
  while (hold.phase() == HoldPhase::kDescend && t < ground_from + 5'000'000) {
    hold.update(t += 10000, Vec3::Zero(), q);
  }
  EXPECT_EQ(hold.phase(), HoldPhase::kLanded);
  EXPECT_NEAR(1e-6 * static_cast<double>(t - ground_from), fp.landed_time_s, 0.0101);
  EXPECT_EQ(hold.command()[0], ocp.thrust_min_m_s2);  // rotors idle
  EXPECT_TRUE(hold.command().tail<3>().isZero());
  (void)descend_from;
  // Stays landed whatever the estimate says; disengaging (never after a descent in flight, see
  // ModeManager) returns to kNone.
  hold.update(t += 10000, Vec3(0.0, 0.0, -2.0), q);
  EXPECT_EQ(hold.phase(), HoldPhase::kLanded);
  hold.disengage();
  EXPECT_FALSE(hold.engaged());
}

TEST(VelocityHold, TouchdownIsNotSeenBeforeTheVerticalLoopHasSettled) {
  // At the start of the descent the vehicle is still at v_z = 0 (it was hovering): that is not
  // the ground. Only after 3 / k_z does a vertical speed near 0 mean touchdown.
  const FailsafeParams fp;
  VelocityHold hold(fp, OcpParams());
  std::int64_t t = kT0;
  hold.engage(t, Vec3::Zero(), Quat::Identity());
  hold.update(t += 10000, Vec3::Zero(), Quat::Identity());  // stopped: hover
  hold.update(t += std::llround(fp.hover_s * 1e6), Vec3::Zero(), Quat::Identity());
  ASSERT_EQ(hold.phase(), HoldPhase::kDescend);
  const std::int64_t descend_from = t;
  while (hold.phase() == HoldPhase::kDescend)
    hold.update(t += 10000, Vec3::Zero(), Quat::Identity());
  const double settle_s = 3.0 / fp.vertical_speed_gain_1_s;
  EXPECT_NEAR(1e-6 * static_cast<double>(t - descend_from), settle_s + fp.landed_time_s, 0.0101);
}

TEST(VelocityHold, ANonFiniteEstimateKeepsThePhaseAndTheLastCommand) {
  VelocityHold hold{FailsafeParams(), OcpParams()};
  hold.engage(kT0, Vec3(5.0, 0.0, 0.0), Quat::Identity());
  const model::Input before = hold.command();
  const model::Input& after =
      hold.update(kT0 + 10000, Vec3(std::nan(""), 0.0, 0.0), Quat::Identity());
  EXPECT_EQ(after, before);
  EXPECT_TRUE(after.allFinite());
  EXPECT_EQ(hold.phase(), HoldPhase::kBrake);
}

}  // namespace
}  // namespace pcvpc::controller
