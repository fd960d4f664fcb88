// Behaviour of VelocityAttitudeFeatureEstimator at its boundary: initialisation, hygiene, gating,
// staleness, feature loss and re-acquisition, delayed-measurement alignment.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <limits>

#include "pcvpc/transport/hygiene.hpp"  // allFinite of the converted message
#include "scenario.hpp"

namespace pcvpc::estimator::testing {
namespace {

constexpr double kT0 = 100.0;  // start time [s] (utime must be positive)

TrajectorySpec hoverThenAggressive() {
  TrajectorySpec s = aggressiveSpec();
  s.ramp_start_s = kT0 + 1.0;
  s.ramp_duration_s = 2.0;
  return s;
}

SensorConfig defaultSensors() {
  SensorConfig c;
  c.gyro_bias0 = Vec3(0.004, -0.003, 0.002);
  c.accel_bias0 = Vec3(0.08, -0.05, 0.1);
  c.tag_latency_min_s = 0.03;
  c.tag_latency_max_s = 0.06;
  return c;
}

void feedUntil(VelocityAttitudeFeatureEstimator& est, const std::vector<Event>& ev, double t_s,
               std::size_t* next) {
  while (*next < ev.size() && ev[*next].arrival_utime <= toUtime(t_s)) feed(est, ev[(*next)++]);
}

TEST(Estimator, InitialisesInFlightFromGyroAccelerometerAndBodyVelocity) {
  // A respawned estimator joins an aggressive flight (up to 7.3 m/s², 2.7 rad/s): the specific
  // force is far from gravity, yet the roll and pitch it starts with match the truth.
  SensorConfig cfg = defaultSensors();
  cfg.accel_bias0 = Vec3::Zero();  // an accelerometer bias is indistinguishable from tilt
  for (const double t_join : {kT0 + 1.3, kT0 + 2.1, kT0 + 4.6}) {
    SyntheticFlight flight(aggressiveSpec(), cfg, 11);
    const auto ev = flight.generate(t_join, t_join + 1.5);
    VelocityAttitudeFeatureEstimator est{EstimatorParams{}};
    std::size_t i = 0;
    while (i < ev.size() && !est.initialised()) feed(est, ev[i++]);
    ASSERT_TRUE(est.initialised()) << t_join;
    const double t_init = toSeconds(est.state()->utime) - t_join;
    EXPECT_GE(t_init, EstimatorParams{}.init_window_s - 0.02) << "aligned, not taken at rest";
    EXPECT_LE(t_init, EstimatorParams{}.init_window_s + 0.05);
    const Truth x = flight.trajectory().at(toSeconds(est.state()->utime));
    const Vec3 f = x.q_wb.conjugate() * x.a_w;  // the motion the accelerometer also measures
    EXPECT_GT(f.norm(), 1.0) << "the vehicle must be accelerating at t = " << t_join;
    const Errors e = score(est, flight.trajectory(), cfg);
    EXPECT_LT(std::abs(deg(e.roll)), 1.0) << t_join;
    EXPECT_LT(std::abs(deg(e.pitch)), 1.0) << t_join;
    EXPECT_LT(e.v_err.norm(), 0.15) << t_join;
  }
}

TEST(Estimator, AtRestInitialisationWouldTiltAnAcceleratingVehicle) {
  // The reason for the in-flight alignment: taking the averaged specific force as gravity while
  // the vehicle accelerates is off by atan(|a_horizontal| / g).
  SensorConfig cfg = defaultSensors();
  cfg.accel_bias0 = Vec3::Zero();
  SyntheticFlight flight(aggressiveSpec(), cfg, 11);
  const auto ev = flight.generate(kT0 + 2.1, kT0 + 3.0);
  EstimatorParams p;
  p.init_rest_gyro_rad_s = 10.0;  // everything counts as rest
  p.init_rest_speed_m_s = 10.0;
  VelocityAttitudeFeatureEstimator est{p};
  std::size_t i = 0;
  while (i < ev.size() && !est.initialised()) feed(est, ev[i++]);
  ASSERT_TRUE(est.initialised());
  const Errors e = score(est, flight.trajectory(), cfg);
  EXPECT_GT(std::max(std::abs(deg(e.roll)), std::abs(deg(e.pitch))), 5.0);
}

TEST(Estimator, InitialisesFromTheFirstMeasurementsInHover) {
  SensorConfig cfg = defaultSensors();
  cfg.accel_bias0 = Vec3::Zero();  // an accelerometer bias is indistinguishable from tilt at rest
  SyntheticFlight flight(hoverSpec(), cfg, 5);
  const auto ev = flight.generate(kT0, kT0 + 0.5);
  VelocityAttitudeFeatureEstimator est{EstimatorParams{}};
  EXPECT_FALSE(est.estimate(toUtime(kT0)).has_value());
  EXPECT_TRUE(est.flags(toUtime(kT0)).has(EstimateFlag::kNotInitialised));
  std::size_t i = 0;
  while (i < ev.size() && !est.initialised()) feed(est, ev[i++]);
  ASSERT_TRUE(est.initialised());
  // 20 IMU samples at 200 Hz: initialised at ~0.095 s.
  EXPECT_LE(toSeconds(est.state()->utime) - kT0, 0.1 + 1e-9);
  const Errors e = score(est, flight.trajectory(), cfg);
  EXPECT_LT(std::abs(deg(e.roll)), 0.5);
  EXPECT_LT(std::abs(deg(e.pitch)), 0.5);
  EXPECT_LT(std::abs(deg(e.yaw)), 4.0);  // one heading sample, σ 1°
  EXPECT_LT(e.v_err.norm(), 0.2);        // one velocity sample, σ 0.05 per axis
  const auto m = est.estimate(est.state()->utime);
  ASSERT_TRUE(m.has_value());
  EXPECT_FALSE(m->flags.has(EstimateFlag::kNotInitialised));
  EXPECT_TRUE(transport::allFinite(toMessage(*m)));
}

TEST(Estimator, ConvergesFromTwentyDegreesOfAttitudeErrorWithinThreeSeconds) {
  // Both in hover and in aggressive flight; zero biases in truth and filter.
  for (const bool aggressive : {false, true}) {
    SensorConfig cfg;
    SyntheticFlight flight(aggressive ? aggressiveSpec() : hoverSpec(), cfg, 11);
    const auto ev = flight.generate(kT0, kT0 + 5.0);
    EstimatorParams p;
    VelocityAttitudeFeatureEstimator est(p);
    const Truth x0 = flight.trajectory().at(kT0);
    // 20° about a horizontal axis (roll and pitch both wrong).
    const Quat q_err = model::quatExp(20.0 * M_PI / 180.0 * Vec3(1, 1, 0).normalized());
    est.initialise(toUtime(kT0), x0.v_w, q_err * x0.q_wb);
    double worst_after_3s = 0;
    double initial = 0;
    run(est, ev, kT0, kT0 + 5.0, [&](const Event& e) {
      const Errors err = score(est, flight.trajectory(), cfg);
      const double rp = std::max(std::abs(err.roll), std::abs(err.pitch));
      if (toSeconds(e.imu.utime) < kT0 + 0.01) initial = std::max(initial, rp);
      if (toSeconds(e.imu.utime) >= kT0 + 3.0) worst_after_3s = std::max(worst_after_3s, rp);
    });
    EXPECT_GT(deg(initial), 10.0) << "aggressive=" << aggressive;  // the error was really there
    EXPECT_LT(deg(worst_after_3s), 1.0) << "aggressive=" << aggressive;
  }
}

TEST(Estimator, CovarianceStaysSymmetricPositiveDefiniteOverAnAggressiveFlight) {
  SensorConfig cfg = defaultSensors();
  SyntheticFlight flight(hoverThenAggressive(), cfg, 2);
  const auto ev = flight.generate(kT0, kT0 + 13.0);
  VelocityAttitudeFeatureEstimator est{EstimatorParams{}};
  double worst_asym = 0, min_eig = 1;
  int k = 0;
  run(est, ev, kT0, kT0 + 13.0, [&](const Event&) {
    if (++k % 50) return;
    const ErrorCovariance& P = est.state()->P;
    worst_asym = std::max(worst_asym, (P - P.transpose()).cwiseAbs().maxCoeff());
    min_eig = std::min(min_eig, Eigen::SelfAdjointEigenSolver<ErrorCovariance>(P).eigenvalues()[0]);
  });
  EXPECT_EQ(worst_asym, 0.0);
  EXPECT_GT(min_eig, 0.0);
  // The gyro bias is learnt (turn-on bias 0.004, −0.003, 0.002 rad/s).
  const Vec3 bg_err = est.state()->x.gyro_bias - flight.gyroBiasAt(est.state()->utime);
  EXPECT_LT(bg_err.norm(), 1.5e-3);
}

TEST(Estimator, DelayedDetectionsReplayToExactlyTheInOrderResult) {
  // Same noise draws, one run with 30–60 ms detection latency and one with none: once every
  // message has arrived the roll-back/replay must give the in-order state bit for bit (up to
  // floating-point reassociation, i.e. 1e-12).
  SensorConfig delayed = defaultSensors();
  SensorConfig immediate = delayed;
  immediate.tag_latency_min_s = immediate.tag_latency_max_s = 0.0;
  SyntheticFlight fd(hoverThenAggressive(), delayed, 9), fi(hoverThenAggressive(), immediate, 9);
  auto ev_d = fd.generate(kT0, kT0 + 6.0);
  auto ev_i = fi.generate(kT0, kT0 + 6.0);
  // Drop the last images whose detections would arrive after the last IMU sample.
  const auto late = [](const Event& e) {
    return e.kind == Event::Kind::kTag && e.tag.utime > toUtime(kT0 + 5.9);
  };
  ev_d.erase(std::remove_if(ev_d.begin(), ev_d.end(), late), ev_d.end());
  ev_i.erase(std::remove_if(ev_i.begin(), ev_i.end(), late), ev_i.end());
  VelocityAttitudeFeatureEstimator a{EstimatorParams{}}, b{EstimatorParams{}};
  for (const Event& e : ev_d) feed(a, e);
  for (const Event& e : ev_i) feed(b, e);
  EXPECT_GT(a.stats().rollbacks, 100);
  EXPECT_EQ(b.stats().rollbacks, 0);
  EXPECT_EQ(a.stats().tag_fused, b.stats().tag_fused);
  const FilterState& sa = *a.state();
  const FilterState& sb = *b.state();
  EXPECT_EQ(sa.utime, sb.utime);
  EXPECT_LT((sa.x.v_w - sb.x.v_w).norm(), 1e-12);
  EXPECT_LT(sa.x.q_wb.angularDistance(sb.x.q_wb), 1e-12);
  EXPECT_LT(std::abs(sa.x.d - sb.x.d), 1e-12);
  EXPECT_LT((sa.P - sb.P).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Estimator, TwentyDegreeOutlierDetectionIsRejectedAndDoesNotMoveTheFeature) {
  SensorConfig cfg = defaultSensors();
  // Also right after a 0.5 s dropout, when the bearing uncertainty is largest.
  cfg.tag_dropouts = {{kT0 + 7.0, kT0 + 7.5}};
  SyntheticFlight flight(hoverThenAggressive(), cfg, 4);
  auto ev = flight.generate(kT0, kT0 + 9.0);
  // Turn two detections into 20° outliers: one at 5.0 s, the first one after the dropout.
  std::vector<std::int64_t> outlier_utimes;
  for (Event& e : ev) {
    if (e.kind != Event::Kind::kTag || !e.tag.detected) continue;
    const double t = toSeconds(e.tag.utime);
    const bool first_at_5 = outlier_utimes.empty() && t >= kT0 + 5.0;
    const bool after_drop = outlier_utimes.size() == 1 && t >= kT0 + 7.5;
    if (!first_at_5 && !after_drop) continue;
    const Quat q = model::fromWxyz(e.tag.q_cl);
    const Vec3 axis = model::tangentBasisOf(q) * Eigen::Vector2d(0.6, 0.8);
    model::toWxyz(model::quatExp(20.0 * M_PI / 180.0 * axis) * q, e.tag.q_cl);
    outlier_utimes.push_back(e.tag.utime);
  }
  ASSERT_EQ(outlier_utimes.size(), 2u);
  VelocityAttitudeFeatureEstimator est{EstimatorParams{}};
  double worst_bearing = 0;
  int rejected = 0;
  for (const Event& e : ev) {
    if (e.kind == Event::Kind::kTag &&
        std::count(outlier_utimes.begin(), outlier_utimes.end(), e.tag.utime)) {
      rejected += est.onTag(fromMessage(e.tag)) ? 0 : 1;
      continue;
    }
    feed(est, e);
    if (e.kind == Event::Kind::kImu && toSeconds(e.imu.utime) > kT0 + 4.9) {
      worst_bearing = std::max(worst_bearing, score(est, flight.trajectory(), cfg).bearing);
    }
  }
  EXPECT_EQ(rejected, 2);
  EXPECT_EQ(est.stats().tag_gated, 2);
  EXPECT_EQ(est.stats().feature_initialisations, 1);
  EXPECT_LT(deg(worst_bearing), 1.0);
}

TEST(Estimator, NonFiniteInputsAreRejectedAndCounted) {
  SensorConfig cfg = defaultSensors();
  SyntheticFlight flight(hoverThenAggressive(), cfg, 6);
  const auto ev = flight.generate(kT0, kT0 + 2.0);
  VelocityAttitudeFeatureEstimator est{EstimatorParams{}};
  std::size_t i = 0;
  feedUntil(est, ev, kT0 + 1.0, &i);
  ASSERT_TRUE(est.initialised());
  const FilterState before = *est.state();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::int64_t t = est.state()->utime + 5000;
  ImuSample imu;
  imu.utime = t;
  imu.gyro_b = Vec3(0.0, nan, 0.0);
  imu.accel_b = Vec3(0.0, 0.0, 9.81);
  VelocityMeasurement vel;
  vel.utime = t;
  vel.v_b = Vec3(inf, 0.0, 0.0);
  vel.sigma_m_s = 0.0;
  HeadingMeasurement hdg;
  hdg.utime = t;
  hdg.yaw_rad = nan;
  hdg.sigma_rad = 0.0;
  TagObservation tag;
  tag.utime = t - 40000;
  tag.detected = true;
  tag.q_cl = Quat::Identity();
  tag.distance_m = nan;
  EXPECT_FALSE(est.onImu(imu));
  EXPECT_FALSE(est.onVelocity(vel));
  EXPECT_FALSE(est.onHeading(hdg));
  EXPECT_FALSE(est.onTag(tag));
  EXPECT_EQ(est.counters().dropped_nonfinite, 4);
  EXPECT_EQ(est.state()->utime, before.utime);
  EXPECT_EQ(est.state()->x.v_w, before.x.v_w);
  EXPECT_EQ(est.state()->P, before.P);
  // The streams carry on afterwards, and the estimate stays finite.
  feedUntil(est, ev, kT0 + 2.0, &i);
  EXPECT_EQ(est.counters().dropped_nonfinite, 4);
  EXPECT_TRUE(transport::allFinite(toMessage(*est.estimate(est.state()->utime))));
}

TEST(Estimator, OutOfOrderInvalidAndTooOldInputsAreRejectedAndCounted) {
  SensorConfig cfg = defaultSensors();
  SyntheticFlight flight(hoverThenAggressive(), cfg, 6);
  const auto ev = flight.generate(kT0, kT0 + 2.0);
  VelocityAttitudeFeatureEstimator est{EstimatorParams{}};
  std::size_t i = 0;
  feedUntil(est, ev, kT0 + 1.0, &i);
  const std::int64_t now = est.state()->utime;
  const transport::InputCounters c0 = est.counters();

  ImuSample imu;
  imu.utime = now;  // duplicate timestamp
  imu.gyro_b = Vec3::Zero();
  imu.accel_b = Vec3(0.0, 0.0, 9.81);
  EXPECT_FALSE(est.onImu(imu));
  imu.utime = now + 5000;
  imu.gyro_b[0] = 100.0;  // beyond gyro_max_rad_s
  EXPECT_FALSE(est.onImu(imu));

  VelocityMeasurement vel;
  vel.utime = now - 100000;  // older than the last VELOCITY on that stream
  vel.v_b = Vec3::Zero();
  vel.sigma_m_s = 0.05;
  EXPECT_FALSE(est.onVelocity(vel));
  vel.utime = now + 1000;
  vel.sigma_m_s = -1.0;  // negative sigma
  EXPECT_FALSE(est.onVelocity(vel));

  TagObservation tag;
  tag.detected = true;
  tag.q_cl = Quat::Identity();
  tag.distance_m = 5.0;
  tag.utime = now - 600'000;  // before the 0.5 s history: too old to be fused at its time
  EXPECT_FALSE(est.onTag(tag));
  tag.utime = now + 10'000'000;  // 10 s in the future
  EXPECT_FALSE(est.onTag(tag));
  tag.utime = now - 1000;
  tag.distance_m = -1.0;  // impossible geometry
  EXPECT_FALSE(est.onTag(tag));
  tag.utime = now - 200'000;  // older than the last TAG accepted on that stream
  tag.distance_m = 5.0;
  EXPECT_FALSE(est.onTag(tag));

  const transport::InputCounters& c = est.counters();
  EXPECT_EQ(c.dropped_order - c0.dropped_order, 3);  // IMU duplicate, old VELOCITY, old TAG
  // gyro range, negative sigma, too old, far future, negative distance
  EXPECT_EQ(c.dropped_invalid - c0.dropped_invalid, 5);
  EXPECT_EQ(c.received, c0.received);
}

TEST(Estimator, MeasurementOlderThanTheHistoryIsRejectedAsTooOld) {
  SensorConfig cfg = defaultSensors();
  cfg.tag_dropouts = {{kT0, kT0 + 10.0}};  // no detections: the TAG stream has no history
  SyntheticFlight flight(hoverSpec(), cfg, 6);
  const auto ev = flight.generate(kT0, kT0 + 2.0);
  VelocityAttitudeFeatureEstimator est{EstimatorParams{}};
  for (const Event& e : ev) {
    if (e.kind != Event::Kind::kTag) feed(est, e);
  }
  TagObservation tag;
  tag.detected = true;
  tag.q_cl = Quat::Identity();
  tag.distance_m = 5.0;
  tag.utime = est.state()->utime - 600'000;  // history_length_s = 0.5
  EXPECT_FALSE(est.onTag(tag));
  EXPECT_EQ(est.stats().too_old, 1);
  EXPECT_EQ(est.counters().dropped_invalid, 1);
  tag.utime = est.state()->utime - 400'000;  // within the history: fused by roll-back
  EXPECT_TRUE(est.onTag(tag));
  EXPECT_EQ(est.stats().feature_initialisations, 1);
  EXPECT_EQ(est.stats().rollbacks, 1);
}

TEST(Estimator, StalledSensorsAreFlaggedAndTheEstimateIsNotExtrapolated) {
  SensorConfig cfg = defaultSensors();
  SyntheticFlight flight(hoverThenAggressive(), cfg, 8);
  const auto ev = flight.generate(kT0, kT0 + 4.0);
  VelocityAttitudeFeatureEstimator est{EstimatorParams{}};
  std::size_t i = 0;
  feedUntil(est, ev, kT0 + 1.5, &i);
  const std::int64_t now = toUtime(kT0 + 1.5);
  EXPECT_TRUE(est.flags(now).none());
  // VELOCITY and HEADING stop for 0.5 s; IMU and TAG continue.
  while (i < ev.size() && ev[i].arrival_utime <= toUtime(kT0 + 2.0)) {
    if (ev[i].kind != Event::Kind::kVelocity && ev[i].kind != Event::Kind::kHeading)
      feed(est, ev[i]);
    ++i;
  }
  const EstimateFlags f = est.flags(toUtime(kT0 + 2.0));
  EXPECT_TRUE(f.has(EstimateFlag::kVelocityStale));
  EXPECT_TRUE(f.has(EstimateFlag::kHeadingStale));
  EXPECT_FALSE(f.has(EstimateFlag::kImuStale));
  EXPECT_FALSE(f.has(EstimateFlag::kTagStale));
  // They resume: flags clear.
  feedUntil(est, ev, kT0 + 2.5, &i);
  EXPECT_TRUE(est.flags(toUtime(kT0 + 2.5)).none());
  // Everything stops: the estimate keeps the last IMU time and every stream is flagged.
  const std::int64_t last = est.state()->utime;
  const auto m = est.estimate(toUtime(kT0 + 3.0));
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->utime, last);
  EXPECT_EQ(m->flags, EstimateFlag::kImuStale | EstimateFlag::kVelocityStale |
                          EstimateFlag::kHeadingStale | EstimateFlag::kTagStale);
}

TEST(Estimator, FeatureIsDeclaredLostAfterItsAgeAndReacquiredOnTheNextDetection) {
  SensorConfig cfg = defaultSensors();
  cfg.tag_dropouts = {{kT0 + 4.0, kT0 + 5.5}};  // 1.5 s without detections (messages still flow)
  SyntheticFlight flight(hoverThenAggressive(), cfg, 12);
  const auto ev = flight.generate(kT0, kT0 + 7.0);
  EstimatorParams p;
  VelocityAttitudeFeatureEstimator est(p);
  std::size_t i = 0;
  feedUntil(est, ev, kT0 + 4.0, &i);
  Estimate m = est.estimate(toUtime(kT0 + 4.0)).value();
  EXPECT_TRUE(m.feature_valid);
  EXPECT_LT(m.feature_age_s, 0.1);
  feedUntil(est, ev, kT0 + 4.9, &i);
  m = est.estimate(toUtime(kT0 + 4.9)).value();
  EXPECT_TRUE(m.feature_valid);  // 0.9 s < feature_lost_age_s
  feedUntil(est, ev, kT0 + 5.4, &i);
  m = est.estimate(toUtime(kT0 + 5.4)).value();
  EXPECT_FALSE(m.feature_valid);
  EXPECT_GT(m.feature_age_s, p.feature_lost_age_s);
  EXPECT_FALSE(m.flags.has(EstimateFlag::kTagStale));  // TAG messages kept coming
  const auto inits = est.stats().feature_initialisations;
  // The first detection after the gap re-initialises the feature; it is accurate at once.
  feedUntil(est, ev, kT0 + 5.7, &i);
  m = est.estimate(toUtime(kT0 + 5.7)).value();
  EXPECT_TRUE(m.feature_valid);
  EXPECT_EQ(est.stats().feature_initialisations, inits + 1);
  const Errors e = score(est, flight.trajectory(), cfg);
  EXPECT_LT(deg(e.bearing), 0.5);
  EXPECT_LT(std::abs(e.dist_rel), 0.03);
}

TEST(Estimator, HeadingAcrossPlusMinusPiIsWrapped) {
  TrajectorySpec spec = aggressiveSpec();
  spec.yaw0 = M_PI - 0.05;  // the yaw oscillation (±0.45 rad) crosses ±π all the time
  spec.ramp_start_s = kT0 + 1.0;
  spec.ramp_duration_s = 1.0;
  SensorConfig cfg = defaultSensors();
  cfg.landmark_p_w = Vec3(-10.0, 0.0, 3.0);  // in front of a vehicle facing −x
  SyntheticFlight flight(spec, cfg, 14);
  const auto ev = flight.generate(kT0, kT0 + 8.0);
  VelocityAttitudeFeatureEstimator est{EstimatorParams{}};
  Rms rms;
  run(est, ev, kT0 + 2.0, kT0 + 8.0,
      [&](const Event&) { rms.add(score(est, flight.trajectory(), cfg)); });
  EXPECT_LT(deg(rms.yaw()), 0.5);
  EXPECT_LT(deg(rms.bearing()), 0.3);
  EXPECT_LE(est.stats().heading_gated, 3);  // a 99.9 % gate drops ~1 in 1000 by chance
}

TEST(Estimator, ImuGapLongerThanTheLimitResetsAndReinitialises) {
  SensorConfig cfg = defaultSensors();
  SyntheticFlight flight(hoverSpec(), cfg, 13);
  const auto ev = flight.generate(kT0, kT0 + 4.0);
  VelocityAttitudeFeatureEstimator est{EstimatorParams{}};
  for (const Event& e : ev) {
    const double t = toSeconds(e.arrival_utime);
    if (e.kind == Event::Kind::kImu && t > kT0 + 1.0 && t < kT0 + 2.5) continue;  // 1.5 s gap
    feed(est, e);
    if (e.kind == Event::Kind::kImu && std::abs(t - (kT0 + 2.5)) < 1e-6) {
      EXPECT_FALSE(est.initialised());  // the first sample after the gap restarts the filter
    }
  }
  EXPECT_EQ(est.stats().resets, 1);
  ASSERT_TRUE(est.initialised());
  const Errors e = score(est, flight.trajectory(), cfg);
  EXPECT_LT(std::abs(deg(e.roll)), 1.0);
}

}  // namespace
}  // namespace pcvpc::estimator::testing
