// The feature's handover along a target sequence (EstimatorParams::target_sequence), against the
// geometry of two tags seen from a synthetic flight: the feature is tag A while A is detected
// (whatever else the frame holds), hands over to B on a frame without A once the estimated
// distance to A is below handover_distance_m, never goes back, and after the handover equals
// B's true bearing and distance.
#include <gtest/gtest.h>

#include "scenario.hpp"

namespace pcvpc::estimator::testing {
namespace {

constexpr double kT0 = 100.0;
constexpr int kIdA = 7, kIdB = 9;

detected_tag_t tagFix(int id, const Vec3& n_c, double d, const Quat& q_ct) {
  detected_tag_t t{};
  t.tag_id = id;
  model::toWxyz(model::bearingQuatFromVector(n_c), t.q_cl);
  for (int i = 0; i < 3; ++i) t.bearing[i] = n_c[i];
  t.distance = d;
  model::toWxyz(q_ct, t.q_ct);
  return t;
}

/// The flight's TAG events rewritten for two tags: A (the generator's landmark, its noisy
/// detection) in tags[] when `a_seen(t)`, B (noise-free, at b_p_w) when `b_seen(t)`; the
/// top-level fields (the perception's target, A) say A.
std::vector<Event> twoTags(std::vector<Event> ev, const SyntheticFlight& flight, const Vec3& b_p_w,
                           const std::function<bool(double)>& a_seen,
                           const std::function<bool(double)>& b_seen) {
  SensorConfig cfg_b = flight.config();
  cfg_b.landmark_p_w = b_p_w;
  for (Event& e : ev) {
    if (e.kind != Event::Kind::kTag) continue;
    tag_detection_t& m = e.tag;
    const double t = toSeconds(m.utime);
    const Truth x = flight.trajectory().at(t);
    m.tags.clear();
    const bool a = m.detected && a_seen(t);
    if (a) {
      Vec3 n(m.bearing[0], m.bearing[1], m.bearing[2]);
      m.tags.push_back(tagFix(kIdA, n, m.distance, model::fromWxyz(m.q_ct)));
    }
    if (b_seen(t)) {
      Vec3 n;
      double d = 0;
      landmarkInCamera(x, cfg_b, &n, &d);
      const Quat q_ct = cfg_b.mount.q_bc.conjugate() * x.q_wb.conjugate() * cfg_b.landmark_q_wl;
      m.tags.push_back(tagFix(kIdB, n, d, q_ct));
    }
    m.detected = a;
    m.num_tags = static_cast<std::int32_t>(m.tags.size());
  }
  return ev;
}

struct Flown {
  Estimate at_1s, at_2s, at_2_5s, at_3_5s;
  std::int64_t handovers = 0;
};

Flown fly(double handover_distance_m, const SyntheticFlight& flight, const std::vector<Event>& ev) {
  EstimatorParams p;
  p.target_sequence = {kIdA, kIdB};
  p.handover_distance_m = handover_distance_m;
  VelocityAttitudeFeatureEstimator est(p);
  Flown r;
  std::size_t i = 0;
  const auto until = [&](double t) {
    while (i < ev.size() && ev[i].arrival_utime <= toUtime(kT0 + t)) feed(est, ev[i++]);
    return est.estimate(toUtime(kT0 + t)).value();
  };
  r.at_1s = until(1.0);
  r.at_2s = until(2.0);
  r.at_2_5s = until(2.5);
  r.at_3_5s = until(3.5);
  r.handovers = est.stats().handovers;
  return r;
}

double angle(const Quat& q, const Vec3& n) {
  return std::acos(std::clamp((q * Vec3::UnitZ()).dot(n.normalized()), -1.0, 1.0));
}

TEST(TargetSequence, FeatureHandsOverToTheNextTagOnlyWithoutTheCurrentOneAndNear) {
  SensorConfig cfg;
  SyntheticFlight flight(hoverSpec(), cfg, 3);  // hover at (−2, 0, 3), A at (6, 0, 3): 8 m
  const Vec3 b_p_w(3.0, 1.5, 3.5);
  // [0, 2) s: A and B in every frame; [2, 4) s: B only.
  const std::vector<Event> ev = twoTags(
      flight.generate(kT0, kT0 + 4.0), flight, b_p_w, [](double t) { return t < kT0 + 2.0; },
      [](double) { return true; });

  // Far from A (8 m > 4 m): no handover; the feature, model-predicted, stays A.
  const Flown far = fly(4.0, flight, ev);
  EXPECT_EQ(far.handovers, 0);
  EXPECT_EQ(far.at_1s.target_id, kIdA);
  EXPECT_EQ(far.at_2_5s.target_id, kIdA);
  EXPECT_NEAR(far.at_1s.distance_m, 8.0, 0.2);
  EXPECT_NEAR(far.at_2_5s.distance_m, 8.0, 0.2);  // predicted: the vehicle hovers
  EXPECT_TRUE(far.at_2_5s.feature_valid);         // 0.5 s < feature_lost_age_s
  EXPECT_FALSE(far.at_3_5s.feature_valid);        // A lost for 1.5 s, no handover

  // Within the handover distance: the first frame without A hands over to B, once.
  const Flown near = fly(10.0, flight, ev);
  EXPECT_EQ(near.handovers, 1);
  EXPECT_EQ(near.at_1s.target_id, kIdA);  // B in the frame too: A stays the feature
  EXPECT_EQ(near.at_2_5s.target_id, kIdB);
  EXPECT_TRUE(near.at_3_5s.feature_valid);
  for (const Estimate* e : {&near.at_2_5s, &near.at_3_5s}) {
    const Truth x = flight.trajectory().at(toSeconds(e->utime));
    SensorConfig cfg_b = cfg;
    cfg_b.landmark_p_w = b_p_w;
    Vec3 n;
    double d = 0;
    landmarkInCamera(x, cfg_b, &n, &d);
    EXPECT_LT(deg(angle(e->q_cl, n)), 0.3);
    EXPECT_NEAR(e->distance_m, d, 0.02 * d);
  }
}

TEST(TargetSequence, NeverHandsBackAndTheLastTagStaysTheTarget) {
  SensorConfig cfg;
  SyntheticFlight flight(hoverSpec(), cfg, 5);
  const Vec3 b_p_w(3.0, -1.0, 3.0);
  // [0, 1) s: A only; [1, 2) s: B only; [2, 4) s: A only again.
  const std::vector<Event> ev = twoTags(
      flight.generate(kT0, kT0 + 4.0), flight, b_p_w,
      [](double t) { return t < kT0 + 1.0 || t >= kT0 + 2.0; },
      [](double t) { return t >= kT0 + 1.0 && t < kT0 + 2.0; });
  const Flown r = fly(10.0, flight, ev);
  EXPECT_EQ(r.handovers, 1);
  EXPECT_EQ(r.at_2s.target_id, kIdB);
  EXPECT_EQ(r.at_2_5s.target_id, kIdB);   // A again in view: B is kept (predicted)
  EXPECT_FALSE(r.at_3_5s.feature_valid);  // B unseen for 1.5 s: lost, not A
  EXPECT_EQ(r.at_3_5s.target_id, kIdB);
}

TEST(TargetSequence, WithoutASequenceTheTopLevelTargetIsFusedAndNoIdIsReported) {
  SensorConfig cfg;
  SyntheticFlight flight(hoverSpec(), cfg, 6);
  const std::vector<Event> ev = twoTags(
      flight.generate(kT0, kT0 + 2.0), flight, Vec3(3.0, 1.5, 3.5), [](double) { return true; },
      [](double) { return true; });
  VelocityAttitudeFeatureEstimator est{EstimatorParams{}};
  for (const Event& e : ev) feed(est, e);
  const Estimate m = est.estimate(toUtime(kT0 + 2.0)).value();
  EXPECT_EQ(m.target_id, -1);
  EXPECT_NEAR(m.distance_m, 8.0, 0.2);
  EXPECT_EQ(est.stats().handovers, 0);
}

}  // namespace
}  // namespace pcvpc::estimator::testing
