#pragma once
/// @file
/// Gate reaching from the five Table I starts (one row per start).

#include "pcvpc/experiments/experiment.hpp"

namespace pcvpc::experiments {

/// The trials, and a report that writes summary.json/.md and the figures to options.out_dir and the
/// data to options.data_dir; the report returns 0 when the experiment's check holds, 1 otherwise.
Campaign gateReachCampaign(const ExperimentOptions& options);

}  // namespace pcvpc::experiments
