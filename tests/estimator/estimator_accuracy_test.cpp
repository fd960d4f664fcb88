// Accuracy and consistency of the estimator over aggressive flights against the flat-trajectory
// truth, with the estimator's accuracy targets. Every run: hover 1 s (auto-initialisation from the
// measurements), a 2 s ramp, then the aggressive segment; ADIS16448-like IMU with turn-on biases
// and bias random walk, velocity σ 0.05 m/s, heading σ 1°, detections at 30 Hz with σ 0.1° / 1 %
// and 30–60 ms latency unless stated.
#include <gtest/gtest.h>

#include <cstdio>

#include "scenario.hpp"

namespace pcvpc::estimator::testing {
namespace {

constexpr double kT0 = 100.0;
constexpr double kSegmentStart = kT0 + 3.0;

TrajectorySpec flightSpec() {
  TrajectorySpec s = aggressiveSpec();
  s.ramp_start_s = kT0 + 1.0;
  s.ramp_duration_s = 2.0;
  return s;
}

SensorConfig sensors(double latency_min_s = 0.03, double latency_max_s = 0.06) {
  SensorConfig c;
  c.gyro_bias0 = Vec3(0.004, -0.003, 0.002);
  c.accel_bias0 = Vec3(0.08, -0.05, 0.1);
  c.tag_latency_min_s = latency_min_s;
  c.tag_latency_max_s = latency_max_s;
  return c;
}

/// Runs one flight; `tamper` may edit the messages first (negative controls).
Rms runSegment(const SensorConfig& cfg, std::uint64_t seed, double seconds,
               const std::function<void(Event&)>& tamper = nullptr) {
  SyntheticFlight flight(flightSpec(), cfg, seed);
  auto ev = flight.generate(kT0, kSegmentStart + seconds);
  if (tamper) {
    for (Event& e : ev) tamper(e);
  }
  VelocityAttitudeFeatureEstimator est{EstimatorParams{}};
  Rms rms;
  run(est, ev, kSegmentStart, kSegmentStart + seconds,
      [&](const Event&) { rms.add(score(est, flight.trajectory(), cfg)); });
  return rms;
}

void print(const char* what, const Rms& r) {
  std::printf(
      "%s: v %.4f m/s, roll %.3f°, pitch %.3f°, yaw %.3f°, bearing %.3f°, distance %.3f %%, "
      "NEES(v,θ) %.2f (n=%d)\n",
      what, r.velocity(), deg(r.roll()), deg(r.pitch()), deg(r.yaw()), deg(r.bearing()),
      100 * r.distRel(), r.meanNees(), r.n);
}

TEST(EstimatorAccuracy, AggressiveThirtySecondSegmentMeetsTheTargets) {
  const SensorConfig cfg = sensors();
  const Rms r = runSegment(cfg, 1, 30.0);
  print("aggressive 30 s", r);
  ASSERT_EQ(r.n, 6001);
  EXPECT_EQ(r.nf, r.n);  // the feature stays valid throughout
  EXPECT_LE(r.velocity(), 0.10);
  EXPECT_LE(deg(r.roll()), 0.5);
  EXPECT_LE(deg(r.pitch()), 0.5);
  EXPECT_LE(deg(r.yaw()), 1.5);
  EXPECT_LE(deg(r.bearing()), 0.5);
  EXPECT_LE(r.distRel(), 0.02);
}

TEST(EstimatorAccuracy, VelocityAttitudeNeesIsConsistent) {
  // 6-DoF NEES of (δv, δθ) averaged over time and 6 independent flights. For a consistent filter
  // its expectation is 6; the samples of one flight are strongly correlated in time, so the band
  // is wide ([3, 9]), and ≥ 90 % of the samples must lie under the 99 % χ²(6) bound 16.81.
  const SensorConfig cfg = sensors();
  double sum = 0;
  int n = 0, inside = 0;
  for (std::uint64_t seed = 21; seed < 27; ++seed) {
    SyntheticFlight flight(flightSpec(), cfg, seed);
    const auto ev = flight.generate(kT0, kSegmentStart + 15.0);
    VelocityAttitudeFeatureEstimator est{EstimatorParams{}};
    run(est, ev, kSegmentStart, kSegmentStart + 15.0, [&](const Event&) {
      const double e = score(est, flight.trajectory(), cfg).nees_nav;
      sum += e;
      inside += e < 16.81 ? 1 : 0;
      ++n;
    });
  }
  const double mean = sum / n;
  std::printf("NEES(v,θ) mean %.2f over %d samples, %.1f %% under χ²₀.₉₉(6)\n", mean, n,
              100.0 * inside / n);
  EXPECT_GE(mean, 3.0);
  EXPECT_LE(mean, 9.0);
  EXPECT_GE(static_cast<double>(inside) / n, 0.90);

  // Negative control: the same flights with VELOCITY messages claiming half their real noise
  // (σ 0.025 instead of 0.05) make the filter overconfident, and the band catches it.
  double sum_bad = 0;
  int n_bad = 0;
  for (std::uint64_t seed = 21; seed < 23; ++seed) {
    const Rms r = runSegment(cfg, seed, 15.0, [](Event& e) {
      if (e.kind == Event::Kind::kVelocity) e.velocity.sigma = 0.025;
    });
    sum_bad += r.nees;
    n_bad += r.n;
  }
  std::printf("overconfident control: NEES(v,θ) mean %.2f\n", sum_bad / n_bad);
  EXPECT_GT(sum_bad / n_bad, 9.0);
}

TEST(EstimatorAccuracy, HalfSecondTagDropoutKeepsBearingAndDistanceDriftSmall) {
  SensorConfig cfg = sensors();
  std::vector<double> starts;
  for (double t = kSegmentStart + 2.0; t < kSegmentStart + 28.0; t += 3.1) {
    starts.push_back(t);
    cfg.tag_dropouts.emplace_back(t, t + 0.5);
  }
  SyntheticFlight flight(flightSpec(), cfg, 31);
  const auto ev = flight.generate(kT0, kSegmentStart + 30.0);
  VelocityAttitudeFeatureEstimator est{EstimatorParams{}};
  std::vector<double> worst_bearing(starts.size(), 0.0), worst_dist(starts.size(), 0.0);
  run(est, ev, kSegmentStart, kSegmentStart + 30.0, [&](const Event& e) {
    const double t = toSeconds(e.imu.utime);
    for (std::size_t k = 0; k < starts.size(); ++k) {
      // The dropout, plus the latency until the first detection after it has arrived.
      if (t < starts[k] || t > starts[k] + 0.5 + 0.07) continue;
      const Errors err = score(est, flight.trajectory(), cfg);
      EXPECT_TRUE(err.feature_valid);
      worst_bearing[k] = std::max(worst_bearing[k], err.bearing);
      worst_dist[k] = std::max(worst_dist[k], std::abs(err.dist_rel));
    }
  });
  for (std::size_t k = 0; k < starts.size(); ++k) {
    std::printf("dropout at %.1f s: bearing drift %.3f°, distance %.2f %%\n", starts[k] - kT0,
                deg(worst_bearing[k]), 100 * worst_dist[k]);
    EXPECT_LE(deg(worst_bearing[k]), 2.0) << "dropout " << k;
    EXPECT_LE(worst_dist[k], 0.05) << "dropout " << k;
  }
  EXPECT_EQ(est.stats().feature_initialisations, 1);  // never lost
}

TEST(EstimatorAccuracy, DelayedDetectionsFusedAtImageTimeAreNoWorseThanTwentyPercent) {
  // Same flights and noise draws with 0 ms and with 30–60 ms detection latency.
  Rms zero, delayed;
  for (std::uint64_t seed : {41, 42}) {
    const Rms z = runSegment(sensors(0.0, 0.0), seed, 15.0);
    const Rms d = runSegment(sensors(0.03, 0.06), seed, 15.0);
    for (const Rms* r : {&z, &d}) {
      Rms& acc = r == &z ? zero : delayed;
      acc.sv += r->sv, acc.sr += r->sr, acc.sp += r->sp, acc.sy += r->sy, acc.sb += r->sb;
      acc.sd += r->sd, acc.nees += r->nees, acc.n += r->n, acc.nf += r->nf;
    }
  }
  print("latency 0 ms    ", zero);
  print("latency 30-60 ms", delayed);
  EXPECT_LE(delayed.bearing(), 1.2 * zero.bearing());
  EXPECT_LE(delayed.distRel(), 1.2 * zero.distRel());
  EXPECT_LE(delayed.velocity(), 1.2 * zero.velocity());
  EXPECT_LE(delayed.roll(), 1.2 * zero.roll());
  EXPECT_LE(delayed.pitch(), 1.2 * zero.pitch());
  EXPECT_LE(delayed.yaw(), 1.2 * zero.yaw());

  // Negative control: the same delayed detections fused as if taken at their arrival time are
  // far worse — so the comparison above does detect a missing roll-back.
  const Rms naive = runSegment(sensors(0.03, 0.06), 41, 15.0, [](Event& e) {
    if (e.kind == Event::Kind::kTag) e.tag.utime = e.tag.processed_utime;
  });
  print("fused at arrival", naive);
  EXPECT_GT(naive.bearing(), 3.0 * zero.bearing());
}

}  // namespace
}  // namespace pcvpc::estimator::testing
