#include "pcvpc/experiments/campaign.hpp"

#include <chrono>

#include "pcvpc/experiments/outputs.hpp"
#include "pcvpc/experiments/parallel_trials.hpp"

namespace pcvpc::experiments {

CampaignResults flyTrials(const Campaign& campaign, const std::vector<std::size_t>& indices,
                          int jobs, const std::string& label) {
  CampaignResults r;
  r.jobs = jobs;
  r.kept.resize(indices.size());
  const auto t0 = std::chrono::steady_clock::now();
  r.outcomes = runTrials(
      indices.size(), [&](std::size_t k) { return campaign.trial(indices[k]); },
      [&](std::size_t k, const runner::TrialConfig& config, const runner::TrialOutcome& outcome) {
        if (campaign.keep)
          r.kept[k] = campaign.keep(indices[k], config, outcome);  // k: one worker's slot
      },
      jobs, label);
  r.wall_s = secondsSince(t0);
  return r;
}

std::vector<std::size_t> allTrials(const Campaign& campaign) {
  std::vector<std::size_t> all(campaign.size);
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  return all;
}

}  // namespace pcvpc::experiments
