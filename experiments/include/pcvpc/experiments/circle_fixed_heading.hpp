#pragma once
/// @file
/// A circle with a fixed heading reference (Fig. 5): the heading the controller chooses.

#include "pcvpc/experiments/experiment.hpp"

namespace pcvpc::experiments {

/// The trials, and a report that writes summary.json/.md and the figures to options.out_dir and the
/// data to options.data_dir; the report returns 0 when the experiment's check holds, 1 otherwise.
Campaign circleFixedHeadingCampaign(const ExperimentOptions& options);

}  // namespace pcvpc::experiments
