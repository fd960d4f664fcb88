// The point-mass minimum time of an arc pass against closed forms: a straight line (r → ∞) is
// bang-bang at sqrt(c² − g²), T = 2 sqrt(L / a); on the 8 m quarter circle the bound the
// performance work quotes (2.086 s, 10.06 m/s peak = sqrt(r sqrt(c² − g²))).
#include <gtest/gtest.h>

#include <cmath>

#include "pcvpc/experiments/fastest_arc.hpp"

namespace pcvpc::experiments {
namespace {

TEST(PointMassPassTime, StraightLineIsBangBang) {
  const double g = 9.81, c = 16.0, L = 12.0;
  const double a = std::sqrt(c * c - g * g);
  EXPECT_NEAR(pointMassPassTime(1e9, L, c, g), 2.0 * std::sqrt(L / a), 1e-5);
}

TEST(PointMassPassTime, QuarterCircleOfEightMetres) {
  const double g = 9.81, c = 16.0, r = 8.0, L = r * M_PI / 2.0;
  const double T = pointMassPassTime(r, L, c, g);
  EXPECT_NEAR(T, 2.086, 0.002);
  // Slower than a line of the same length (the turn takes thrust), and than L / v_max at the
  // turn's speed limit v_max = sqrt(r sqrt(c² − g²)) (a pass from rest never averages v_max).
  EXPECT_GT(T, pointMassPassTime(1e9, L, c, g));
  EXPECT_GT(T, L / std::sqrt(r * std::sqrt(c * c - g * g)));
}

}  // namespace
}  // namespace pcvpc::experiments
