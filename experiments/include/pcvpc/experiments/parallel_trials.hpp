#pragma once
/// @file
/// Many lockstep trials on a pool of threads, with progress on stderr.

#include <string>
#include <vector>

#include "pcvpc/runner/trial.hpp"

namespace pcvpc::experiments {

/// Runs `configs` on `jobs` threads, reporting progress on stderr (a bar with ETA on a terminal,
/// plain lines otherwise). Results are in the order of `configs`; a trial that throws is a failed
/// outcome whose reason names the exception.
std::vector<runner::TrialOutcome> runTrials(const std::vector<runner::TrialConfig>& configs,
                                            int jobs, const std::string& label);

/// A duration as "42s" or "3m07s".
std::string formatDuration(double seconds);

}  // namespace pcvpc::experiments
