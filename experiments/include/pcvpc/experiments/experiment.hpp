#pragma once
/// @file
/// The paper's experiments (§V) on the lockstep runner, by name. Each experiment has its own file
/// and is split the same way: the trials (what to fly), the summary (rows of summary.json and
/// summary.md) and the figures (PNG plots, from data files). It offers them as a Campaign
/// (campaign.hpp): the trials, and a report (summary and figures) from every trial's outcome, so
/// that shards of the campaign can fly apart and a merge report them (shards.hpp).
///
/// Where the outputs go: summary.json, summary.md and the PNG figures (what people read) go to
/// `out_dir`; the data behind them (trials.csv, .dat tracks, gnuplot .gp scripts) go to
/// `data_dir`, by default `<out_dir>/data`. `./pcvpc results` writes the first to
/// docs/results/<experiment>/ and the second to runs/<experiment>/ (not in git).

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "pcvpc/experiments/campaign.hpp"
#include "pcvpc/runner/trial.hpp"

namespace pcvpc::experiments {

/// One part of a campaign: the trials whose campaign index i has i mod count == index.
struct ShardSpec {
  int index = 0;  ///< I, 0 ≤ I < N
  int count = 1;  ///< N ≥ 1
  bool holds(std::size_t trial) const {
    return trial % static_cast<std::size_t>(count) == static_cast<std::size_t>(index);
  }
};

/// Parses "I/N" (0 ≤ I < N, N ≥ 1); throws params::ConfigError naming --shard and the allowed
/// range otherwise.
ShardSpec parseShard(const std::string& text);

/// Options shared by every experiment (from the command line).
struct ExperimentOptions {
  std::string out_dir;         ///< summaries and figures
  std::string data_dir;        ///< data files and gnuplot scripts; empty: `<out_dir>/data`
  int trials = 0;              ///< trials per row; 0 = the experiment's default
  int jobs = 0;                ///< parallel trials; 0 = number of cores
  std::uint64_t seed = 1;      ///< base seed; trial k of a row uses seed + k
  runner::StackParams stack;   ///< from --config (defaults otherwise)
  std::string config_path;     ///< the --config file `stack` came from; empty: the defaults
  /// The --config file as a layer (runner::ParamsLayer), loaded again over each scenario's own
  /// params by stackFor; empty without --config.
  std::vector<runner::ParamsLayer> config_layers;
  std::vector<double> speeds;  ///< override of the speed list (trajectory experiments)
  /// Scenarios (names of config/scenarios/ or YAML files) flown in place of the experiment's own:
  /// the gate reach's starts, or the one trajectory a trajectory experiment sweeps. Empty: the
  /// paper's.
  std::vector<std::string> scenarios;
  bool quick = false;  ///< reduced form for tests: fewer rows, shorter flights
  /// Set: fly only this shard's trials and write them for `pcvpc_experiment merge` (shards.hpp)
  /// instead of the summary.
  std::optional<ShardSpec> shard;

  /// The stack a flight of `scenario` gets: `stack` (the built-in defaults with --config, or what
  /// code set), then the scenario's vehicle: and node sections, then --config again, so that the
  /// precedence is runner::stackFor's (defaults < scenario < --config). `stack` itself for a
  /// scenario that carries neither.
  runner::StackParams stackFor(const sim::Scenario& scenario) const;
  /// Sets config_path, config_layers and stack from the --config file `path` (empty: the
  /// defaults); with one --scenario file (the trajectory a sweep flies), `stack` is that
  /// scenario's (stackFor), so that everything the experiment derives from `stack` is the vehicle
  /// it flies.
  void loadConfig(const std::string& path);
};

/// The scenarios an experiment flies: options.scenarios, else `defaults`.
std::vector<sim::Scenario> experimentScenarios(const ExperimentOptions& options,
                                               const std::vector<std::string>& defaults);
/// The one trajectory scenario a trajectory experiment sweeps over speeds: options.scenarios
/// (exactly one), else `default_name`. Throws params::ConfigError naming --scenario otherwise.
sim::Scenario sweptScenario(const ExperimentOptions& options, const std::string& default_name);

/// One experiment of the registry.
struct Experiment {
  std::string name;    ///< command-line name, e.g. "gate-reach"
  std::string title;   ///< one line, for listings
  double full_wall_s;  ///< wall time of the full form on 2 cores (ETA of `./pcvpc results`) [s]
  /// What the experiment flies and how it reports it, for these options.
  std::function<Campaign(const ExperimentOptions& options)> campaign;
};

/// Every experiment, in the order `./pcvpc results` runs them.
const std::vector<Experiment>& experiments();

/// Names accepted by runExperiment().
std::vector<std::string> experimentNames();

/// The experiment named `name`, or nullptr.
const Experiment* findExperiment(const std::string& name);

/// Runs a named experiment and writes its outputs; returns 0, or 1 when the experiment ran but a
/// check it states failed to hold (e.g. a flight failed), 2 for an unknown name. With
/// options.shard, flies that shard's trials and writes them (writeShard) instead; returns 0.
int runExperiment(const std::string& name, const ExperimentOptions& options);

}  // namespace pcvpc::experiments
