#include "pcvpc/controller/estimate_acceptance.hpp"

#include <algorithm>

#include <cmath>

namespace pcvpc::controller {
namespace {

bool normOk(const double* q) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  return n > 0.5 && n < 1.5;
}

}  // namespace

EstimateVerdict judgeEstimate(const state_estimate_t& est, const state_estimate_t* last) {
  if (!transport::allFinite(est)) return EstimateVerdict::kNonFinite;
  if (last != nullptr) {
    if (est.utime == last->utime && est.image_utime == last->image_utime)
      return EstimateVerdict::kRepeat;
    if (est.utime < last->utime ||
        (est.utime == last->utime && est.image_utime < last->image_utime))
      return EstimateVerdict::kOutOfOrder;
  }
  if (est.flags & state_estimate_t::FLAG_NOT_INITIALISED) return EstimateVerdict::kNotInitialised;
  if (!normOk(est.q_wb) || (est.feature_valid && (!normOk(est.q_cl) || !(est.distance > 0.0))))
    return EstimateVerdict::kInvalid;
  return EstimateVerdict::kAccept;
}

bool acceptEstimate(const state_estimate_t& est, const state_estimate_t* last,
                    transport::InputCounters* counters) {
  switch (judgeEstimate(est, last)) {
    case EstimateVerdict::kAccept:
      return true;
    case EstimateVerdict::kOutOfOrder:
      ++counters->dropped_order;
      return false;
    case EstimateVerdict::kInvalid:
      ++counters->dropped_invalid;
      return false;
    case EstimateVerdict::kNonFinite:
      ++counters->dropped_nonfinite;
      return false;
    case EstimateVerdict::kRepeat:
    case EstimateVerdict::kNotInitialised:
      return false;
  }
  return false;
}

bool readyToArm(const state_estimate_t& est, const ArmingParams& arming) {
  const double max_sigma = arming.max_attitude_sigma_deg * M_PI / 180.0;
  return est.feature_valid && est.flags == 0 && est.sigma_att[0] <= max_sigma &&
         est.sigma_att[1] <= max_sigma;
}

std::int64_t estimateTimeOnNodeClock(std::int64_t estimate_utime, std::int64_t arrival_utime,
                                     std::int64_t max_latency_us) {
  return arrival_utime -
         std::clamp(arrival_utime - estimate_utime, std::int64_t{0}, max_latency_us);
}

}  // namespace pcvpc::controller
