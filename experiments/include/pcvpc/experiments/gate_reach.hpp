#pragma once
/// @file
/// Gate reaching from the five Table I starts (one row per start).

#include "pcvpc/experiments/experiment.hpp"

namespace pcvpc::experiments {

/// Flies the trials, writes summary.json/.md and the figures to options.out_dir and the data to
/// options.data_dir; returns 0 when the experiment's check holds, 1 otherwise.
int runGateReach(const ExperimentOptions& options, int jobs);

}  // namespace pcvpc::experiments
