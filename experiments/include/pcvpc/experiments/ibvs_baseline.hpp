#pragma once
/// @file
/// The ibvs-baseline experiment: gate reaching from the five Table I starts and the quarter circle
/// at a few speeds, PCVPC and the classical IBVS baseline (controller/…/ibvs/) side by side in the
/// same harness, to show what the predictive controller adds.

#include "pcvpc/experiments/experiment.hpp"

namespace pcvpc::experiments {

/// Writes summary.json (rows with task, controller, trials, successes and start or speed_mps),
/// summary.md and the PNG figures (paths, image tracks, altitude) to options.out_dir, trials.csv,
/// the tracks and the gnuplot scripts to options.data_dir. The report returns 0 when every PCVPC
/// flight succeeded, 1 otherwise (IBVS failures are a result, not a failed check).
Campaign ibvsBaselineCampaign(const ExperimentOptions& options);

}  // namespace pcvpc::experiments
