// The autopilot's own estimate (attitude filter, barometer, vertical filter) against the truth and
// against the noise statistics it is configured with, and its layered failsafe: braking on a
// fresh STATE_ESTIMATE, on the velocity sensor alone, levelling with neither.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "pcvpc/state_estimate_t.hpp"
#include "pcvpc/transport/channels.hpp"
#include "sim_test_util.hpp"

namespace pcvpc::sim {
namespace {

using transport::RecordingPublisher;

using model::tiltDeg;

/// Angle between the true and the estimated thrust axis (the tilt error; yaw is not compared:
/// the board has no yaw reference) [deg].
double tiltErrorDeg(const Quat& truth, const Quat& est) {
  const double c = (truth * Vec3::UnitZ()).dot(est * Vec3::UnitZ());
  return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / M_PI;
}

TEST(Autopilot, PreArmHoverHoldsOnItsOwnEstimate) {
  SimParams p;  // noise on: the board's IMU and barometer with their error models
  Scenario sc = test::hoverScenario(20.0);
  Simulator sim(p, sc, test::kStart);
  sim.setCameraEnabled(false);
  RecordingPublisher out;
  double max_err = 0.0, max_tilt = 0.0, max_vz = 0.0;
  test::run(sim, 20.0, out, [&](std::int64_t) {
    max_err = std::max(max_err, tiltErrorDeg(sim.state().q_wb, sim.autopilotAttitude()));
    max_tilt = std::max(max_tilt, tiltDeg(sim.state().q_wb));
    max_vz = std::max(max_vz, std::fabs(sim.state().v_w.z()));
  });
  const Vec3 drift = sim.state().p_w - sc.initial.p_w;
  std::printf("pre-arm hover 20 s: tilt error max %.3f deg, true tilt max %.3f deg, |v_z| max "
              "%.3f m/s, drift (%.2f, %.2f, %.2f) m, status %s\n",
              max_err, max_tilt, max_vz, drift.x(), drift.y(), drift.z(),
              sim.status().reason.c_str());
  EXPECT_EQ(sim.status().state, +sim_status_t::STATE_FINISHED);
  // Accelerometer bias tilts the estimate by atan(|b_xy| / g) (3 sigma 1.24 deg); an accelerometer-
  // levelled hover cannot sense a constant velocity: the velocity sensor holds it in place.
  EXPECT_LT(max_err, 1.5);
  EXPECT_LT(max_vz, 0.15);
  EXPECT_LT(drift.head<2>().norm(), 2.0);  // level-only drifted 32 m here (accelerometer bias)
  EXPECT_LT(std::fabs(drift.z()), 0.5);
}


TEST(Autopilot, AttitudeFilterTracksTheTruthInAManoeuvre) {
  SimParams p;  // noise on
  Scenario sc = test::hoverScenario(15.0);
  sc.bounds.max_distance_m = 1e4;
  Simulator sim(p, sc, test::kStart);
  sim.setCameraEnabled(false);
  RecordingPublisher out;
  std::int64_t cmd_t = test::kStart;
  double max_err = 0.0, max_tilt = 0.0, sum2 = 0.0;
  int n = 0;
  // 10 s of 20 Hz weaving commands (±0.6 rad/s about a level, altitude-holding attitude; the test's
  // pilot looks at the truth, the autopilot does not fly here, only estimates).
  test::run(sim, 10.0, out, [&](std::int64_t now) {
    const VehicleState& st = sim.state();
    if ((now - test::kStart) % 50000 == 0) {
      const double t = 1e-6 * static_cast<double>(now - test::kStart);
      const Quat level(Eigen::AngleAxisd(model::yawOf(st.q_wb), Vec3::UnitZ()));
      const Vec3 e = 3.0 * model::quatErrorVector(level, st.q_wb);
      const double c = (9.81 - 2.0 * st.v_w.z()) / std::max(0.5, (st.q_wb * Vec3::UnitZ()).z());
      sim.applyControl(test::command(cmd_t += 50000, c,
                                     Vec3(e.x() + 0.6 * std::sin(2.1 * t),
                                          e.y() + 0.6 * std::cos(1.7 * t), 0.3)),
                       now);
    }
    const double err = tiltErrorDeg(st.q_wb, sim.autopilotAttitude());
    max_err = std::max(max_err, err);
    max_tilt = std::max(max_tilt, tiltDeg(st.q_wb));
    sum2 += err * err;
    ++n;
  });
  std::printf("manoeuvre 10 s (true tilt up to %.1f deg): tilt error max %.2f deg, rms %.2f deg\n",
              max_tilt, max_err, std::sqrt(sum2 / n));
  ASSERT_GT(max_tilt, 10.0);  // it is a manoeuvre
  // Gyro integration with the estimated bias (turn-on bias 0.005 rad/s, learned by k_i) plus the
  // accelerometer pulled toward the tilted specific force while ‖f‖ stays within the gate of g
  // (a coordinated, altitude-holding weave keeps it there): a few degrees, never tens.
  EXPECT_LT(max_err, 5.0);
  EXPECT_LT(std::sqrt(sum2 / n), 3.0);
}

TEST(Autopilot, AttitudeFilterInAHoverIsWithinTheAccelerometerBiasTilt) {
  SimParams p;  // noise on
  Simulator sim(p, test::hoverScenario(30.0), test::kStart);
  sim.setCameraEnabled(false);
  RecordingPublisher out;
  test::run(sim, 15.0, out);  // gyro bias learned
  double max_err = 0.0;
  test::run(sim, 10.0, out, [&](std::int64_t) {
    max_err = std::max(max_err, tiltErrorDeg(sim.state().q_wb, sim.autopilotAttitude()));
  });
  // An accelerometer bias b tilts the measured "up" by atan(|b_xy| / g): with the turn-on sigma
  // per axis, 3 sigma of the horizontal part is 3 · √2 · 0.05 m/s^2 -> 1.24 deg.
  const double bound = std::atan(3.0 * std::sqrt(2.0) * p.sensors.accel_turn_on_bias_sigma_m_s2 /
                                 p.vehicle.gravity_mps2) *
                       180.0 / M_PI;
  std::printf("hover: tilt error max %.3f deg (bound %.2f deg)\n", max_err, bound);
  EXPECT_LT(max_err, bound);
}

TEST(Autopilot, BarometerNoiseLagAndBiasWalkMatchTheConfiguration) {
  {  // white noise: sigma of the samples about a constant altitude
    Barometer::Params bp;
    bp.bias_random_walk_m_sqrt_s = 0.0;
    Barometer b(bp, 7, 3.0);
    double s2 = 0.0;
    const int n = 20000;
    for (int k = 0; k < n; ++k) {
      b.propagate(3.0, 0.001);
      const double z = b.sample();
      s2 += (z - 3.0) * (z - 3.0);
    }
    EXPECT_NEAR(std::sqrt(s2 / n), bp.noise_sigma_m, 0.03 * bp.noise_sigma_m);
  }
  {  // lag: step response of the first-order lag reaches 1 - 1/e at tau
    Barometer::Params bp;
    bp.noise_sigma_m = 0.0;
    bp.bias_random_walk_m_sqrt_s = 0.0;
    Barometer b(bp, 7, 0.0);
    double t63 = -1.0;
    for (int k = 1; k <= 200; ++k) {
      b.propagate(1.0, 0.001);
      if (t63 < 0.0 && b.sample() >= 1.0 - std::exp(-1.0)) t63 = 0.001 * k;
    }
    EXPECT_NEAR(t63, bp.lag_s, 0.0011);
  }
  {  // bias random walk: var(b(T)) = σ_rw² T over independent boards
    Barometer::Params bp;
    bp.noise_sigma_m = 0.0;
    const double T = 100.0;
    const int boards = 400;
    double v = 0.0;
    for (int i = 0; i < boards; ++i) {
      Barometer b(bp, streamSeed(1000 + i, kStreamBaro), 0.0);
      for (int k = 0; k < static_cast<int>(T * bp.rate_hz); ++k) b.sample();
      v += b.bias() * b.bias();
    }
    const double expect = bp.bias_random_walk_m_sqrt_s * std::sqrt(T);
    EXPECT_NEAR(std::sqrt(v / boards), expect, 0.1 * expect);  // 400 boards: ~3.5 % sigma
  }
}

TEST(Autopilot, VerticalSpeedFromBarometerAndAccelerometerTracksTheTruth) {
  SimParams p;  // noise on
  Scenario sc = test::hoverScenario(20.0);
  Simulator sim(p, sc, test::kStart);
  sim.setCameraEnabled(false);
  RecordingPublisher out;
  std::int64_t cmd_t = test::kStart;
  double max_err = 0.0;
  // Climb and sink at up to ~1 m/s (the test's pilot on the truth).
  test::run(sim, 12.0, out, [&](std::int64_t now) {
    const VehicleState& st = sim.state();
    if ((now - test::kStart) % 50000 == 0) {
      const double t = 1e-6 * static_cast<double>(now - test::kStart);
      const Quat level(Eigen::AngleAxisd(model::yawOf(st.q_wb), Vec3::UnitZ()));
      const Vec3 e = 3.0 * model::quatErrorVector(level, st.q_wb);
      const double c = 9.81 + 3.0 * (std::sin(0.8 * t) - st.v_w.z());
      sim.applyControl(test::command(cmd_t += 50000, c, e), now);
    }
    if (now - test::kStart > 3'000'000)
      max_err = std::max(max_err, std::fabs(sim.autopilotVerticalSpeed() - st.v_w.z()));
  });
  std::printf("vertical speed estimate: max error %.3f m/s\n", max_err);
  EXPECT_LT(max_err, 0.15);
}

// ------------------------------------------------------------------ braking failsafe

/// A vehicle in level flight at `speed` m/s along +x at 5 m altitude, far from any bound.
Scenario fastFlight(double speed) {
  Scenario sc = test::hoverScenario(40.0);
  sc.initial.p_w = Vec3(-2.0, 0.0, 5.0);
  sc.initial.v_w = Vec3(speed, 0.0, 0.0);
  sc.bounds.min_altitude_m = 0.0;
  sc.bounds.max_distance_m = 1e4;
  return sc;
}

/// The estimator's message from the truth in a frame yawed by `yaw_offset` from W (the two boards'
/// yaw references need not agree), with sigma-noise on the velocity.
state_estimate_t estimateOf(const VehicleState& s, std::int64_t utime, double yaw_offset,
                            GaussianRng* rng, double sigma) {
  state_estimate_t m{};
  m.utime = utime;
  m.flight_id = 0;
  const Quat q_ew(Eigen::AngleAxisd(yaw_offset, Vec3::UnitZ()));
  const Vec3 v = q_ew * s.v_w + sigma * rng->normal3();
  for (int i = 0; i < 3; ++i) m.v_w[i] = v[i];
  model::toWxyz(q_ew * s.q_wb, m.q_wb);
  m.q_cl[0] = m.q_ct[0] = 1.0;
  m.target_id = -1;
  m.flags = 0;
  return m;
}

struct BrakeRun {
  double entry_speed = 0.0, distance = 0.0, max_tilt = 0.0;
  Simulator::FailsafeLaw law = Simulator::FailsafeLaw::kLevel;
  std::optional<Simulator::Touchdown> td;
  bool idle = false;
};

/// 0.5 s of MPC commands holding the flight, then (commanded or by timeout) the failsafe until
/// landing. `estimate_until_s`: STATE_ESTIMATE at 100 Hz until then (after the start), < 0 none.
BrakeRun flyFailsafe(SimParams p, bool commanded, double estimate_until_s, double speed = 8.0) {
  Simulator sim(p, fastFlight(speed), test::kStart);
  sim.setCameraEnabled(false);
  RecordingPublisher out;
  GaussianRng rng(11);
  std::int64_t cmd_t = test::kStart;
  BrakeRun r;
  test::run(sim, 30.0, out, [&](std::int64_t now) {
    const double t = 1e-6 * static_cast<double>(now - test::kStart);
    if ((now - test::kStart) % 50000 == 0 && (t < 0.5 || commanded)) {
      sim.applyControl(test::command(cmd_t += 50000, 9.81, Vec3::Zero(),
                                     t < 0.5 ? control_cmd_t::MODE_MPC
                                             : control_cmd_t::MODE_FAILSAFE),
                       now);
    }
    if ((now - test::kStart) % 10000 == 0 && t < estimate_until_s) {
      sim.applyEstimate(estimateOf(sim.state(), now, 0.6, &rng, 0.03), now);
    }
    if (sim.failsafeEntries() > 0) r.max_tilt = std::max(r.max_tilt, tiltDeg(sim.state().q_wb));
  });
  EXPECT_EQ(sim.failsafeEntries(), 1);
  r.entry_speed = sim.failsafeEntryVelocity().head<2>().norm();
  r.law = sim.failsafeLaw();
  r.td = sim.lastTouchdown();
  if (r.td) r.distance = (r.td->p_w - sim.failsafeEntryPosition()).head<2>().norm();
  r.idle = sim.failsafePhase() == Simulator::FailsafePhase::kLanded &&
           sim.state().thrust_n.maxCoeff() < 0.05 * p.motors.max_thrust_n;
  std::printf("failsafe (%s, law %d) from %.2f m/s: stopped and landed %.2f m from the entry "
              "(bound v^2/(2*3)+1 = %.2f m), touchdown %.3f m/s down, %.3f m/s horizontal, "
              "max tilt %.1f deg, rotors idle %d\n",
              commanded ? "commanded" : "timeout", static_cast<int>(r.law), r.entry_speed,
              r.distance, r.entry_speed * r.entry_speed / 6.0 + 1.0, r.td ? r.td->speed_mps : -1.0,
              r.td ? r.td->horizontal_speed_mps : -1.0, r.max_tilt, r.idle);
  return r;
}

void expectStoppedAndLanded(const BrakeRun& r) {
  ASSERT_TRUE(r.td.has_value());
  EXPECT_GT(r.entry_speed, 7.0);
  // Braking at >= 3 m/s^2 stops within v^2 / (2 · 3 m/s^2), plus 1 m for the reaction.
  EXPECT_LE(r.distance, r.entry_speed * r.entry_speed / (2.0 * 3.0) + 1.0);
  EXPECT_LE(r.td->horizontal_speed_mps, 0.3);
  EXPECT_LE(r.td->speed_mps, 0.8);
  EXPECT_FALSE(r.td->crash);
  EXPECT_LT(r.max_tilt, 60.0);
  EXPECT_TRUE(r.idle);
}

TEST(AutopilotFailsafe, TimeoutBrakesOnAFreshEstimateThenLands) {
  SimParams p;
  const BrakeRun r = flyFailsafe(p, /*commanded=*/false, /*estimate_until_s=*/1e9);
  EXPECT_EQ(r.law, Simulator::FailsafeLaw::kBrakeEstimate);
  expectStoppedAndLanded(r);
}

TEST(AutopilotFailsafe, ASlowStopHoldsItsPlaceThroughTheHoverAndTheDescent) {
  // From 0.7 m/s the braking bound is 1.08 m, and the ~8 s of hover and descent that follow are
  // where a proportional-only velocity hold creeps: a tilt error e of the board's own attitude
  // estimate (its accelerometer's turn-on bias) pushes g·tan(e) sideways, which such a hold
  // answers with a steady velocity error g·tan(e)/k. The integral term removes it.
  SimParams p;
  const BrakeRun with = flyFailsafe(p, /*commanded=*/false, 1e9, /*speed=*/0.7);
  SimParams p_only = p;
  p_only.autopilot.hold_velocity_integral_1_s2 = 0.0;
  const BrakeRun without = flyFailsafe(p_only, /*commanded=*/false, 1e9, /*speed=*/0.7);
  ASSERT_TRUE(with.td.has_value());
  ASSERT_TRUE(without.td.has_value());
  EXPECT_LE(with.distance, with.entry_speed * with.entry_speed / (2.0 * 3.0) + 1.0);
  EXPECT_LT(with.distance, without.distance);
  EXPECT_LE(with.td->horizontal_speed_mps, 0.3);
}

TEST(AutopilotFailsafe, CommandedFailsafeBrakesOnTheVelocitySensorAlone) {
  SimParams p;  // velocity_sensor_to_autopilot on by default
  const BrakeRun r = flyFailsafe(p, /*commanded=*/true, /*estimate_until_s=*/-1.0);
  EXPECT_EQ(r.law, Simulator::FailsafeLaw::kBrakeVelocitySensor);
  expectStoppedAndLanded(r);
}

TEST(AutopilotFailsafe, SwitchesToTheVelocitySensorWhenTheEstimateGoesStale) {
  SimParams p;
  const BrakeRun r = flyFailsafe(p, /*commanded=*/false, /*estimate_until_s=*/1.2);
  EXPECT_EQ(r.law, Simulator::FailsafeLaw::kBrakeVelocitySensor);
  expectStoppedAndLanded(r);
}

TEST(AutopilotFailsafe, WithoutAnyVelocitySourceItLevelsAndCoasts) {
  SimParams p;
  p.autopilot.velocity_sensor_to_autopilot = false;
  const BrakeRun r = flyFailsafe(p, /*commanded=*/true, /*estimate_until_s=*/-1.0);
  EXPECT_EQ(r.law, Simulator::FailsafeLaw::kLevel);
  ASSERT_TRUE(r.td.has_value());
  EXPECT_FALSE(r.td->crash);
  EXPECT_LE(r.td->speed_mps, 0.8);
  EXPECT_TRUE(r.idle);
  // No velocity feedback but the drag the accelerometer feels (rotor and body drag tilt the
  // measured "up"): the flight is not braked, it touches down with horizontal speed left.
  EXPECT_GT(r.td->horizontal_speed_mps, 0.3);
}

TEST(AutopilotFailsafe, NodeHealthReportsTheLaw) {
  SimParams p;
  Simulator sim(p, fastFlight(3.0), test::kStart);
  sim.setCameraEnabled(false);
  RecordingPublisher out;
  EXPECT_EQ(sim.health().failsafe_law, +node_health_t::LAW_NONE);
  ASSERT_TRUE(sim.applyControl(
      test::command(test::kStart + 1, 0.0, Vec3::Zero(), control_cmd_t::MODE_FAILSAFE),
      test::kStart));
  sim.advanceTo(test::kStart + 100000, out);
  EXPECT_EQ(sim.health().failsafe_law, +node_health_t::LAW_BRAKE_VELOCITY_SENSOR);
  GaussianRng rng(3);
  ASSERT_TRUE(sim.applyEstimate(estimateOf(sim.state(), sim.nowUtime(), 0.0, &rng, 0.0),
                                sim.nowUtime()));
  sim.advanceTo(sim.nowUtime() + 1000, out);
  EXPECT_EQ(sim.health().failsafe_law, +node_health_t::LAW_BRAKE_ESTIMATE);
  // A flagged-stale velocity is not braked on.
  state_estimate_t stale = estimateOf(sim.state(), sim.nowUtime(), 0.0, &rng, 0.0);
  stale.flags = state_estimate_t::FLAG_VELOCITY_STALE;
  ASSERT_TRUE(sim.applyEstimate(stale, sim.nowUtime()));
  sim.advanceTo(sim.nowUtime() + 1000, out);
  EXPECT_EQ(sim.health().failsafe_law, +node_health_t::LAW_BRAKE_VELOCITY_SENSOR);
  EXPECT_EQ(sim.health().received, 3);  // 1 CONTROL + 2 STATE_ESTIMATE
}

}  // namespace
}  // namespace pcvpc::sim
