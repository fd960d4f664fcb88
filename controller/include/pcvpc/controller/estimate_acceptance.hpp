#pragma once
/// @file
/// Which STATE_ESTIMATE messages a controller acts on. Both controllers (ControllerNode and
/// IbvsControllerNode) use this one rule, so they see the same estimates.

#include "pcvpc/controller/controller_params.hpp"
#include "pcvpc/state_estimate_t.hpp"
#include "pcvpc/transport/hygiene.hpp"

namespace pcvpc::controller {

enum class EstimateVerdict {
  kAccept,          ///< usable: newer than the last accepted one, initialised, valid
  kRepeat,          ///< same IMU time and same fused image as the last accepted: not an error
  kOutOfOrder,      ///< older than the last accepted one (counted in dropped_order)
  kNotInitialised,  ///< FLAG_NOT_INITIALISED: not usable, not an error
  kInvalid,         ///< q_wb, or with a valid feature q_cl or distance, unusable (dropped_invalid)
  kNonFinite,       ///< a non-finite field (dropped_nonfinite)
};

/// The verdict on `est` given the last accepted estimate (`last`, nullptr before the first).
///
/// In order means a newer IMU time, or the same one with a newer fused image: the estimator
/// publishes right after fusing a detection as well as at its fixed rate. The same IMU time with
/// the same image is a repeat of what the controller has (its fixed-rate estimate right after that
/// publication, or while the IMU is late). Quaternions must have a norm in (0.5, 1.5) (they are
/// normalised by the user) and a valid feature a positive distance.
EstimateVerdict judgeEstimate(const state_estimate_t& est, const state_estimate_t* last);

/// judgeEstimate() with the rejections counted in `counters`; true when `est` is accepted.
bool acceptEstimate(const state_estimate_t& est, const state_estimate_t* last,
                    transport::InputCounters* counters);

/// Whether `est` lets a mission start (ArmingParams): roll and pitch 1σ below the bound, a valid
/// feature and no estimator flag. The controller then still needs its first cold solve.
bool readyToArm(const state_estimate_t& est, const ArmingParams& arming);

/// The time an estimate refers to, on the receiving node's clock [us]: its utime when the latency
/// it implies (arrival − utime) is in [0, max_latency_us], else the arrival minus the nearest
/// bound. The sender's and the receiver's clocks agree within the receiver-clock check (1 s), but
/// not necessarily to the millisecond (a sender started before a wall-clock step); plans and the
/// mission clock are placed on the receiver's own clock, where its ticks play them.
std::int64_t estimateTimeOnNodeClock(std::int64_t estimate_utime, std::int64_t arrival_utime,
                                     std::int64_t max_latency_us);

}  // namespace pcvpc::controller
