#pragma once
/// @file
/// The one place where the estimator's values (estimator_io.hpp) meet the LCM messages: IMU,
/// VELOCITY, HEADING and TAG in, STATE_ESTIMATE out. EstimatorNode, replay tools and tests use
/// these; the estimator library itself never sees a message. Each conversion copies field by
/// field (no normalisation, no validation: the estimator checks its inputs at its boundary), so a
/// message → value → message round trip is exact for every field the value carries.

#include "pcvpc/estimator/estimator_io.hpp"
#include "pcvpc/heading_t.hpp"
#include "pcvpc/imu_t.hpp"
#include "pcvpc/state_estimate_t.hpp"
#include "pcvpc/tag_detection_t.hpp"
#include "pcvpc/velocity_t.hpp"

namespace pcvpc::estimator {

ImuSample fromMessage(const imu_t& m);
VelocityMeasurement fromMessage(const velocity_t& m);
HeadingMeasurement fromMessage(const heading_t& m);
/// Takes utime, detected, q_cl, distance and the PnP rotation q_ct; the detector's diagnostics
/// (corners, PnP translation, id, margins) are not the estimator's inputs and stay in the message.
TagObservation fromMessage(const tag_detection_t& m);
Estimate fromMessage(const state_estimate_t& m);

imu_t toMessage(const ImuSample& v);
velocity_t toMessage(const VelocityMeasurement& v);
heading_t toMessage(const HeadingMeasurement& v);
/// The TAG fields the observation carries; every other field is zero (tag_id = -1 when not
/// detected, q_ct identity when the observation has none), as a detector's message would have them.
tag_detection_t toMessage(const TagObservation& v);
state_estimate_t toMessage(const Estimate& v);

/// EstimateFlags ↔ state_estimate_t::FLAG_* bits (bits the library does not know are dropped).
std::int32_t toMessageFlags(EstimateFlags f);
EstimateFlags fromMessageFlags(std::int32_t bits);

}  // namespace pcvpc::estimator
