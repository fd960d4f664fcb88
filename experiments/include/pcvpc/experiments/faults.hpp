#pragma once
/// @file
/// Fault campaign: the 8 m/s quarter circle (3 passes) and gate reach 3 under each injected fault
/// (frame drops, occlusions, a blank camera, sensor dropouts, an IMU gap, a solver failure burst,
/// a malformed-message flood, a restart of each flight node), the fault starting at a seeded
/// random time. One row per (fault, scenario): successes under the Table I / II rules outside the
/// fault's window, and safety over the whole flight.

#include "pcvpc/experiments/experiment.hpp"

namespace pcvpc::experiments {

/// The trials, and a report that writes summary.json/.md and the figures of the worst trial of each
/// row to options.out_dir and the data to options.data_dir; the report returns 0 when every target
/// holds (100 % success for the faults the stack must ride through, 100 % safe for all), 1
/// otherwise.
Campaign faultsCampaign(const ExperimentOptions& options);

}  // namespace pcvpc::experiments
