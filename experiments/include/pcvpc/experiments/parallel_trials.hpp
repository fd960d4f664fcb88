#pragma once
/// @file
/// Many lockstep trials on a pool of threads, with progress on stderr.

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "pcvpc/runner/trial.hpp"

namespace pcvpc::experiments {

/// Runs `configs` on `jobs` threads, reporting progress on stderr (a bar with ETA on a terminal,
/// plain lines otherwise). Results are in the order of `configs`; a trial that throws is a failed
/// outcome whose reason names the exception.
std::vector<runner::TrialOutcome> runTrials(const std::vector<runner::TrialConfig>& configs,
                                            int jobs, const std::string& label);

/// As above for `n` trials whose configs are built on the worker that flies them (`config_of(k)`,
/// k = 0 … n − 1; an exception from it is rethrown once every worker has stopped), with
/// `after(k, config, outcome)` called on that worker right after trial k.
std::vector<runner::TrialOutcome> runTrials(
    std::size_t n, const std::function<runner::TrialConfig(std::size_t k)>& config_of,
    const std::function<void(std::size_t k, const runner::TrialConfig&,
                             const runner::TrialOutcome&)>& after,
    int jobs, const std::string& label);

/// A duration as "42s" or "3m07s".
std::string formatDuration(double seconds);

}  // namespace pcvpc::experiments
