// Table II's fastest row, flown on the lockstep runner (deterministic): at 10 m/s the paper's
// trapezoid asks for 18.7 m/s² at the end of its ramp, past c_max = 16 m/s². With the perception
// objective the stack still succeeds in ≥ 95 % of the experiment's 20 randomised trials under
// Table II's rules, and the true feature stays within 0.02 of the FOV bound it was given in every
// successful trial: a flight at the thrust limit must not ride the landmark out of the bound.
#include <gtest/gtest.h>

#include <algorithm>
#include <thread>

#include "pcvpc/evaluation/verdict.hpp"
#include "pcvpc/experiments/parallel_trials.hpp"
#include "pcvpc/experiments/success_rate.hpp"

namespace pcvpc::experiments {
namespace {

TEST(SuccessRate, TenMetresPerSecondWithThePerceptionObjectiveKeepsTheTrueFeatureInBounds) {
  ExperimentOptions opt;
  constexpr double kSpeed = 10.0;
  constexpr int kPasses = 3, kTrials = 20;
  const sim::Scenario arc = sweptScenario(opt, "quarter_circle");
  const runner::Mission mission =
      runner::missionFor(arc.atSpeed(kSpeed, kPasses), opt.stack.controller.camera_mount);
  std::vector<runner::TrialConfig> trials;
  for (int k = 0; k < kTrials; ++k) trials.push_back(randomisedTrial(opt, mission, kSpeed, true, k));

  const int jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const std::vector<runner::TrialOutcome> out = runTrials(trials, jobs, "success-rate");
  evaluation::RowTally row_tally;
  for (std::size_t k = 0; k < out.size(); ++k) {
    const auto& s = out[k].summary;
    row_tally.add(s);
    std::cout << "trial " << k << ": " << evaluation::verdictLine(s)
              << "; true feature past the bound " << evaluation::text(s.max_true_fov_violation, 3)
              << "\n";
  }
  std::cout << row_tally.successes << "/" << kTrials << " successes; true feature past the bound "
            << evaluation::text(row_tally.max_true_fov_violation_successful, 3) << " (successful trials)\n";
  EXPECT_GE(row_tally.successes, 19);
  ASSERT_TRUE(row_tally.max_true_fov_violation_successful.has_value());
  EXPECT_LE(*row_tally.max_true_fov_violation_successful, 0.02);
}

}  // namespace
}  // namespace pcvpc::experiments
