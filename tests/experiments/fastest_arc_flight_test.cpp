// The fastest quarter circle's headline, flown on the lockstep runner (deterministic): with the
// camera tilted up by 20°, the thrust-limited reference 0.8 m/s² under the collective the
// controller commands (c_max = 16 m/s² less its 0.8 m/s² reserve), whose pass is
// within 1.10 of the point-mass minimum time, succeeds in ≥ 95 % of the experiment's 20
// randomised trials under Table II's rules; the true feature stays within 0.02 of the FOV bound
// in every successful trial.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "pcvpc/evaluation/verdict.hpp"
#include "pcvpc/experiments/fastest_arc.hpp"
#include "pcvpc/experiments/parallel_trials.hpp"

namespace pcvpc::experiments {
namespace {

TEST(FastestArc, TiltedCameraFliesWithinTenPercentOfThePointMassBound) {
  ExperimentOptions opt;
  const FastestArcRow row = fastestArcRow(opt, FastestArcVariant{20.0, false}, 0.8, 3, 20);
  const auto& arc = row.mission.scenario.mission.arc;
  const double length = arc.radius_m * std::abs(arc.phi_end_rad - arc.phi_start_rad);
  const double bound =
      pointMassPassTime(arc.radius_m, length, opt.stack.controller.ocp.thrust_max_m_s2, 9.81);
  const double pass = row.mission.eval.trajectory->duration() / 3.0;
  EXPECT_LE(pass / bound, 1.10);

  const int jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const std::vector<runner::TrialOutcome> out = runTrials(row.trials, jobs, "fastest-arc");
  evaluation::RowTally row_tally;
  for (std::size_t k = 0; k < out.size(); ++k) {
    row_tally.add(out[k].summary);
    if (!out[k].summary.success) {
      std::cout << "trial " << k << ": " << evaluation::verdictLine(out[k].summary) << "\n";
    }
  }
  std::cout << "pass " << pass << " s, bound " << bound << " s, ratio " << pass / bound << "; "
            << row_tally.successes << "/20 successes; true feature past the bound "
            << evaluation::text(row_tally.max_true_fov_violation_successful, 3) << "\n";
  EXPECT_GE(row_tally.successes, 19);
  ASSERT_TRUE(row_tally.max_true_fov_violation_successful.has_value());
  EXPECT_LE(*row_tally.max_true_fov_violation_successful, 0.02);
}

}  // namespace
}  // namespace pcvpc::experiments
