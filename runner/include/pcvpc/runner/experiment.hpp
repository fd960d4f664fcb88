#pragma once
/// @file
/// The paper's experiments (§V) on the lockstep runner: trial lists, parallel execution with a
/// progress bar, and the outputs (summary.json with a `rows` list, summary.md, CSVs, PNG plots).

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pcvpc/runner/trial.hpp"

namespace pcvpc::runner {

/// Options shared by every experiment (from the command line).
struct ExperimentOptions {
  std::string out_dir;
  int trials = 0;              ///< trials per row; 0 = the experiment's default
  int jobs = 0;                ///< parallel trials; 0 = number of cores
  std::uint64_t seed = 1;      ///< base seed; trial k of a row uses seed + k
  StackParams stack;           ///< from --config (defaults otherwise)
  std::vector<double> speeds;  ///< override of the speed list (trajectory experiments)
  bool quick = false;          ///< reduced form for tests: fewer rows, shorter flights
};

/// Runs `configs` on `jobs` threads, reporting progress on stderr (a bar with ETA on a terminal,
/// plain lines otherwise). Results are in the order of `configs`.
std::vector<TrialOutcome> runTrials(const std::vector<TrialConfig>& configs, int jobs,
                                    const std::string& label);

/// Names accepted by runExperiment().
std::vector<std::string> experimentNames();

/// Runs a named experiment and writes its outputs; returns 0, or 1 when the experiment ran but a
/// check it states failed to hold (e.g. a flight failed), 2 for an unknown name.
int runExperiment(const std::string& name, const ExperimentOptions& options);

}  // namespace pcvpc::runner
