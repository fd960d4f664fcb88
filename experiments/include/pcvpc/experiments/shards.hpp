#pragma once
/// @file
/// Campaign shards: `pcvpc_experiment NAME --shard I/N --out DIR` flies the trials i ≡ I (mod N)
/// and writes them to DIR; `pcvpc_experiment merge DIR... --out OUT` checks that the shards hold
/// every trial of one campaign exactly once and writes the same summaries and figures as a run
/// without shards (the rows of summary.json byte for byte). Any scheduler can run the shards
/// (tools/cluster/: GNU parallel, Slurm array jobs): each is a plain process with no shared state.
///
/// A shard directory holds
/// - `shard.yaml`: experiment, shard I of N, the campaign fingerprint, the campaign's trial count,
///   the trials written, wall time and jobs, and the options that define the trials (trials, seed,
///   quick, speeds, scenarios, config); written last, so a directory without it is unfinished;
/// - `config.yaml`: a copy of the --config file, when there was one;
/// - `trials/<index>.trial`: one binary record per trial (trial_record.hpp: the FlightSummary, the
///   counters of the outcome, the full truth track, the detections and what the experiment
///   keeps), every number stored as its bytes so that a merge rebuilds exactly what the unsharded
///   run would have used.

#include <string>
#include <vector>

#include "pcvpc/experiments/campaign.hpp"
#include "pcvpc/experiments/experiment.hpp"

namespace pcvpc::experiments {

/// 16 hex digits identifying a campaign: the experiment name, the number of trials and the
/// options that change them (trials, seed, quick, speeds, scenarios and the text of scenario
/// files, the text of the config file). Shards of one campaign have the same fingerprint.
std::string campaignFingerprint(const std::string& name, const ExperimentOptions& options,
                                std::size_t campaign_trials);

/// Flies `options.shard`'s trials of `campaign` on `jobs` threads and writes the shard directory
/// `options.out_dir` (replacing an earlier shard.yaml and trials/ there).
void writeShard(const Experiment& experiment, const Campaign& campaign,
                const ExperimentOptions& options, int jobs);

/// Merges shard directories into the outputs of one run (`out_dir`, `data_dir` as in
/// ExperimentOptions) and returns the report's code (0, or 1 when the experiment's check failed).
/// Throws params::ConfigError naming the directories when they are not shards of one campaign
/// (different experiments, fingerprints or shard counts), and the trial indices when trials are
/// missing (with the shards that should hold them) or appear more than once (with the
/// directories holding them).
int mergeShards(const std::vector<std::string>& shard_dirs, const std::string& out_dir,
                const std::string& data_dir);

}  // namespace pcvpc::experiments
