#pragma once
/// @file
/// The ground-truth channel. Defined here, in sim/, on purpose: no flight-software module
/// (perception, estimator, controller) may include this header or name the channel (DESIGN §1).
/// Only the simulator and evaluation tools use it.

namespace pcvpc::sim {

/// Channel of truth_t at >= 100 Hz: pose, velocity, rates, landmark, true bearing/distance.
inline constexpr const char* kSimTruth = "SIM_TRUTH";

}  // namespace pcvpc::sim
