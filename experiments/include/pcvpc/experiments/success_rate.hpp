#pragma once
/// @file
/// Success rate with and without the perception objective, randomised trials (Table II).

#include "pcvpc/experiments/experiment.hpp"

namespace pcvpc::experiments {

/// The trials, and a report that writes summary.json/.md and the figures to options.out_dir and the
/// data to options.data_dir; the report returns 0 when the experiment's check holds, 1 otherwise.
Campaign successRateCampaign(const ExperimentOptions& options);

/// Table II's randomisation of trial k of a row (`row_key`, e.g. the speed, enters the seed):
/// start position (σ 0.15 m per axis, 0.1 m in z), heading (σ 3°), sensor noise seed, perception
/// latency U(5, 15) ms, controller latency U(2, 8) ms.
runner::TrialConfig randomisedTrial(const ExperimentOptions& options,
                                    const runner::Mission& mission, double row_key, bool perception,
                                    int k);

}  // namespace pcvpc::experiments
