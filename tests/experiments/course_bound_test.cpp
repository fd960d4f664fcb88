// The point-mass course bound against closed forms and against an independent integration:
// collinear gates at one height are a straight dash at the horizontal thrust limit
// sqrt(c² − g²), T = sqrt(2 L / a); a gate straight above is a climb at c − g; a slalom's solution
// is re-integrated in fine RK4 steps and must pass every gate with the thrust bound met; an extra
// gate can only cost time; finer transcriptions agree.
#include <gtest/gtest.h>

#include <cmath>

#include "pcvpc/experiments/course_bound.hpp"

namespace pcvpc::experiments {
namespace {

using model::Vec3;

constexpr double kG = 9.81, kC = 16.0;

TEST(CourseBound, CollinearGatesAreAStraightDash) {
  const Vec3 start(0.0, 0.0, 2.0);
  const CourseBound b =
      pointMassCourseTime(start, {Vec3(4.0, 0.0, 2.0), Vec3(8.0, 0.0, 2.0), Vec3(12.0, 0.0, 2.0)});
  ASSERT_TRUE(b.converged) << b.message;
  const double a = std::sqrt(kC * kC - kG * kG);
  EXPECT_NEAR(b.time_s, std::sqrt(2.0 * 12.0 / a), 2e-3 * b.time_s);
  // Each leg ends where the dash passes the gate: t = sqrt(2 x / a).
  EXPECT_NEAR(b.leg_time_s[0], std::sqrt(2.0 * 4.0 / a), 5e-3);
}

TEST(CourseBound, GateStraightAboveIsAClimbAtThrustMinusGravity) {
  const CourseBound b = pointMassCourseTime(Vec3::Zero(), {Vec3(0.0, 0.0, 5.0)});
  ASSERT_TRUE(b.converged) << b.message;
  EXPECT_NEAR(b.time_s, std::sqrt(2.0 * 5.0 / (kC - kG)), 2e-3 * b.time_s);
}

/// Position at the end of every interval by RK4 in 200 sub-steps of the piecewise-constant
/// acceleration: independent of the transcription's exact update.
std::vector<Vec3> integrateFinely(const CourseBound& b) {
  std::vector<Vec3> p_out{b.p_w.front()};
  Vec3 p = b.p_w.front(), v = Vec3::Zero();
  for (std::size_t n = 0; n < b.a_w.size(); ++n) {
    const double h = b.dt_s[n] / 200.0;
    for (int s = 0; s < 200; ++s) {
      // ṗ = v, v̇ = a (constant): the RK4 stages of the pair (p, v).
      const Vec3 k1p = v, k1v = b.a_w[n];
      const Vec3 k2p = v + 0.5 * h * k1v, k2v = b.a_w[n];
      const Vec3 k3p = v + 0.5 * h * k2v, k3v = b.a_w[n];
      const Vec3 k4p = v + h * k3v, k4v = b.a_w[n];
      p += h / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p);
      v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    }
    p_out.push_back(p);
  }
  return p_out;
}

TEST(CourseBound, SlalomSolutionFliesThroughEveryGateWithinThrust) {
  const Vec3 start(0.0, 0.0, 2.0);
  const std::vector<Vec3> gates{Vec3(8.0, 3.0, 2.0), Vec3(15.0, -2.0, 3.0), Vec3(23.0, 2.0, 2.0)};
  // Coarser than the experiments' 120 intervals, to keep the test short (SLSQP's dense subproblem
  // grows with the cube of the variables).
  CourseBoundOptions coarse;
  coarse.intervals = 40;
  const CourseBound b = pointMassCourseTime(start, gates, coarse);
  ASSERT_TRUE(b.converged) << b.message;
  const std::vector<Vec3> p = integrateFinely(b);
  int end = 0;
  for (std::size_t i = 0; i < gates.size(); ++i) {
    end += b.leg_intervals[i];
    EXPECT_LT((p[end] - gates[i]).norm(), 1e-6) << "gate " << i;
  }
  for (const Vec3& a : b.a_w) EXPECT_LE((a + Vec3(0.0, 0.0, kG)).norm(), kC + 1e-6);

  // Passing the first two gates is a constraint the last gate alone does not have.
  const CourseBound last_only = pointMassCourseTime(start, {gates.back()}, coarse);
  ASSERT_TRUE(last_only.converged) << last_only.message;
  EXPECT_GT(b.time_s, last_only.time_s + 0.05);

  // A transcription twice as fine agrees to within 1 % and is not slower beyond the tolerances.
  CourseBoundOptions fine;
  fine.intervals = 80;
  const CourseBound b2 = pointMassCourseTime(start, gates, fine);
  ASSERT_TRUE(b2.converged) << b2.message;
  EXPECT_NEAR(b2.time_s, b.time_s, 0.01 * b.time_s);
  EXPECT_LE(b2.time_s, b.time_s + 1e-3);
}

TEST(CourseBound, RefusesBadInput) {
  EXPECT_THROW(pointMassCourseTime(Vec3::Zero(), {}), std::invalid_argument);
  EXPECT_THROW(pointMassCourseTime(Vec3::Zero(), {Vec3(NAN, 0.0, 0.0)}), std::invalid_argument);
  CourseBoundOptions few;
  few.intervals = 10;
  EXPECT_THROW(pointMassCourseTime(Vec3::Zero(), {Vec3(1, 0, 0), Vec3(2, 0, 0)}, few),
               std::invalid_argument);
}

}  // namespace
}  // namespace pcvpc::experiments
