// The estimate-acceptance rule both controllers use: order by (IMU time, fused image time), repeats
// ignored without counting, uninitialised estimates skipped, unusable quaternions, distances and
// non-finite fields counted as drops.
#include <gtest/gtest.h>

#include <cmath>

#include "pcvpc/controller/estimate_acceptance.hpp"

namespace pcvpc::controller {
namespace {

state_estimate_t estimate(std::int64_t utime, std::int64_t image_utime) {
  state_estimate_t e{};
  e.utime = utime;
  e.image_utime = image_utime;
  e.q_wb[0] = e.q_cl[0] = 1.0;
  e.distance = 5.0;
  e.feature_valid = true;
  return e;
}

TEST(EstimateAcceptance, OrderIsImuTimeThenFusedImageTime) {
  const state_estimate_t last = estimate(1000, 500);
  EXPECT_EQ(judgeEstimate(estimate(1000, 500), nullptr), EstimateVerdict::kAccept);
  EXPECT_EQ(judgeEstimate(estimate(2000, 500), &last), EstimateVerdict::kAccept);
  EXPECT_EQ(judgeEstimate(estimate(1000, 600), &last), EstimateVerdict::kAccept);  // new image
  EXPECT_EQ(judgeEstimate(estimate(1000, 500), &last), EstimateVerdict::kRepeat);
  EXPECT_EQ(judgeEstimate(estimate(1000, 400), &last), EstimateVerdict::kOutOfOrder);
  EXPECT_EQ(judgeEstimate(estimate(900, 900), &last), EstimateVerdict::kOutOfOrder);
}

TEST(EstimateAcceptance, UnusableEstimatesAreRejectedAndCountedByKind) {
  transport::InputCounters c;
  const state_estimate_t last = estimate(1000, 500);
  state_estimate_t uninit = estimate(2000, 500);
  uninit.flags |= state_estimate_t::FLAG_NOT_INITIALISED;
  EXPECT_FALSE(acceptEstimate(uninit, &last, &c));
  EXPECT_FALSE(acceptEstimate(estimate(1000, 500), &last, &c));  // repeat
  EXPECT_EQ(c.dropped(), 0);                                     // neither is an error
  EXPECT_FALSE(acceptEstimate(estimate(900, 500), &last, &c));
  EXPECT_EQ(c.dropped_order, 1);
  state_estimate_t bad_q = estimate(2000, 500);
  bad_q.q_wb[0] = 0.2;  // norm 0.2
  EXPECT_FALSE(acceptEstimate(bad_q, &last, &c));
  state_estimate_t bad_d = estimate(2000, 500);
  bad_d.distance = 0.0;
  EXPECT_FALSE(acceptEstimate(bad_d, &last, &c));
  bad_d.feature_valid = false;  // the distance only matters with a valid feature
  EXPECT_TRUE(acceptEstimate(bad_d, &last, &c));
  EXPECT_EQ(c.dropped_invalid, 2);
  state_estimate_t nan = estimate(2000, 500);
  nan.v_w[1] = NAN;
  EXPECT_FALSE(acceptEstimate(nan, &last, &c));
  EXPECT_EQ(c.dropped_nonfinite, 1);
}

}  // namespace
}  // namespace pcvpc::controller
