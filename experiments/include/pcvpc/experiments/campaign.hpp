#pragma once
/// @file
/// An experiment as a campaign of trials, split the way sharding needs it: (a) the trials — trial
/// i's config is a pure function of the options and i, seeds included, so any subset can be flown
/// anywhere; (b) flying them (all of them, or one shard's); (c) the report — rows and figures from
/// the outcomes of every trial, in campaign order. A run does (a), (b) and (c) in one process; a
/// sharded run does (b) for the trials i ≡ I (mod N) and writes them (shards.hpp), and the merge
/// does (c) from the shards' records.

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "pcvpc/runner/trial.hpp"

namespace pcvpc::experiments {

/// What a report needs of a flown trial beyond its outcome, as rows of numbers (e.g. the truth
/// samples read from the trial's log); empty for most experiments.
using KeptData = std::vector<std::vector<double>>;

/// Every trial of a campaign, flown, in campaign order.
struct CampaignResults {
  std::vector<runner::TrialOutcome> outcomes;
  std::vector<KeptData> kept;  ///< per trial, what Campaign::keep returned (empty without keep)
  double wall_s = 0;           ///< wall time of the trials [s] (merged: the shards' sum)
  int jobs = 1;                ///< parallel trials (merged: the largest of the shards')
};

struct Campaign {
  std::size_t size = 0;  ///< number of trials
  /// (a) Trial i's config. Called on the worker that flies it, so an expensive preparation (a
  /// fault campaign's arming time) runs in parallel and only for the trials flown.
  std::function<runner::TrialConfig(std::size_t i)> trial;
  /// Optional: what the report needs of trial i beyond its outcome, taken right after it flew
  /// (on the same worker, after trial(i)).
  std::function<KeptData(std::size_t i, const runner::TrialConfig& config,
                         const runner::TrialOutcome& outcome)>
      keep;
  /// Optional: the evaluation spec of trial i for an outcome read back from a shard, from what
  /// `keep` took; by default trial(i).mission.eval (give this when trial(i) is expensive).
  std::function<pcvpc::evaluation::EvaluationSpec(std::size_t i, const KeptData& kept)> evaluation;
  /// (c) Writes summary.json, summary.md, the figures and the data; returns 0 when the
  /// experiment's check holds, 1 otherwise.
  std::function<int(const CampaignResults& results)> report;
};

/// The campaign of a list of trials that holds every trial's config (`trials.configs`) and whose
/// report is `report(trials, results)`: the common shape of the experiments without per-trial
/// preparation or kept data.
template <class Trials, class Report>
Campaign campaignOfConfigs(Trials trials, Report report) {
  const auto t = std::make_shared<const Trials>(std::move(trials));
  Campaign c;
  c.size = t->configs.size();
  c.trial = [t](std::size_t i) { return t->configs[i]; };
  c.report = [t, report](const CampaignResults& r) { return report(*t, r); };
  return c;
}

/// The outcomes of `indices` (campaign indices, in that order) flown on `jobs` threads with
/// progress on stderr; `wall_s` and `jobs` of the result are this run's.
CampaignResults flyTrials(const Campaign& campaign, const std::vector<std::size_t>& indices,
                          int jobs, const std::string& label);

/// Every trial of the campaign, 0 … size − 1.
std::vector<std::size_t> allTrials(const Campaign& campaign);

}  // namespace pcvpc::experiments
