// Gate passages from hand-made tracks whose crossings are known by construction: straight lines
// through, beside, and backwards through gates at any yaw, and courses flown out of order.
#include <gtest/gtest.h>

#include <cmath>

#include "pcvpc/evaluation/gate_crossing.hpp"

namespace pcvpc::evaluation {
namespace {

using model::Quat;
using model::Vec3;

/// A gate facing a viewer at −x_W when yaw = 0 (z_L = +x_W, y_L down), yawed about z_W.
GateGeometry gateAt(const Vec3& p, double yaw_deg, double inner = 1.5) {
  GateGeometry g;
  g.p_w = p;
  const Quat facing_minus_x(0.5, -0.5, 0.5, -0.5);
  g.q_wl = Quat(Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Vec3::UnitZ())) * facing_minus_x;
  g.inner_m = inner;
  return g;
}

/// A straight track from a to b in `n` samples, 10 ms apart.
std::vector<TrackSample> line(const Vec3& a, const Vec3& b, int n = 101, double t0 = 0.0) {
  std::vector<TrackSample> t;
  for (int i = 0; i < n; ++i) t.push_back({t0 + 0.01 * i, a + (b - a) * (double(i) / (n - 1))});
  return t;
}

TEST(GateCrossing, StraightThroughTheCentreAtAnyYaw) {
  for (double yaw : {0.0, 30.0, -45.0}) {
    const GateGeometry g = gateAt(Vec3(5.0, 1.0, 3.0), yaw);
    const Vec3 normal = g.q_wl * Vec3::UnitZ();
    // From 4 m in front to 2 m behind, along the normal, offset 0.3 m right (x_L).
    const Vec3 right = g.q_wl * Vec3::UnitX();
    const auto track = line(g.p_w - 4.0 * normal + 0.3 * right, g.p_w + 2.0 * normal + 0.3 * right);
    const auto c = gateCrossings(track, {g});
    ASSERT_EQ(c.size(), 1u) << yaw;
    EXPECT_TRUE(c[0].inside);
    EXPECT_NEAR(c[0].at_l.x(), 0.3, 1e-9);
    EXPECT_NEAR(c[0].at_l.y(), 0.0, 1e-9);
    EXPECT_NEAR(c[0].margin_m, 0.75 - 0.3, 1e-9);
    EXPECT_NEAR(c[0].t_s, 1.0 * 4.0 / 6.0, 1e-9);  // 4 of 6 m in 1 s
    EXPECT_TRUE(courseFlown(c, 1));
  }
}

TEST(GateCrossing, BesideTheOpeningIsAMiss) {
  const GateGeometry g = gateAt(Vec3(5.0, 0.0, 3.0), 0.0);
  // 1 m to the side of the centre: outside the 1.5 m opening, inside the capture zone.
  const auto c = gateCrossings(line(Vec3(0.0, 1.0, 3.0), Vec3(8.0, 1.0, 3.0)), {g});
  ASSERT_EQ(c.size(), 1u);
  EXPECT_FALSE(c[0].inside);
  EXPECT_NEAR(c[0].margin_m, 0.75 - 1.0, 1e-9);
  EXPECT_FALSE(courseFlown(c, 1));
}

TEST(GateCrossing, BackwardsOrFarAwayIsNoPassage) {
  const GateGeometry g = gateAt(Vec3(5.0, 0.0, 3.0), 0.0);
  EXPECT_TRUE(gateCrossings(line(Vec3(8.0, 0.0, 3.0), Vec3(0.0, 0.0, 3.0)), {g}).empty());
  // The plane crossed 10 m beside the gate: beyond the capture zone.
  EXPECT_TRUE(gateCrossings(line(Vec3(0.0, 10.0, 3.0), Vec3(8.0, 10.0, 3.0)), {g}).empty());
}

TEST(GateCrossing, CourseMustBeFlownInOrder) {
  const GateGeometry g1 = gateAt(Vec3(5.0, 0.0, 3.0), 0.0);
  const GateGeometry g2 = gateAt(Vec3(12.0, 0.0, 3.0), 0.0);
  const auto through = line(Vec3(0.0, 0.0, 3.0), Vec3(15.0, 0.0, 3.0), 301);
  const auto in_order = gateCrossings(through, {g1, g2});
  ASSERT_EQ(in_order.size(), 2u);
  EXPECT_LT(in_order[0].t_s, in_order[1].t_s);
  EXPECT_TRUE(courseFlown(in_order, 2));
  // The same track judged against the course g2, g1: g1 is passed while g2 is the target (not a
  // passage of g2), then g2; g1 is never passed again.
  const auto reversed = gateCrossings(through, {g2, g1});
  ASSERT_EQ(reversed.size(), 1u);
  EXPECT_FALSE(courseFlown(reversed, 2));
}

}  // namespace
}  // namespace pcvpc::evaluation
