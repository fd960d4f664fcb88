#pragma once
/// @file
/// Every mission type flown at its fastest, for the failsafe rows of the fault campaign and the
/// stop tests: where a failsafe has the most speed to take off, the stopping distance is longest.
///
/// Each case is the configuration its own experiment flies (vehicle, reference, objective), with
/// the altitude bound off (a failsafe landing must reach the ground to be judged) and the
/// distance bound off (how far the vehicle drifts is measured against the braking bound, not cut
/// short by the simulator).

#include <string>
#include <vector>

#include "pcvpc/experiments/experiment.hpp"
#include "pcvpc/runner/trial.hpp"

namespace pcvpc::experiments {

struct FastestPointCase {
  std::string name;           ///< row label: the mission type and its speed
  runner::TrialConfig trial;  ///< the flight, randomised as its experiment's trial k
  /// Mission time of the reference's fastest point (trajectories; for a multi-pass arc, in the
  /// middle pass); a gate reach: mid-approach [s].
  double fastest_mission_s = 0.0;
  double fastest_speed_mps = 0.0;  ///< the reference's speed there (gate reach: 0, none) [m/s]
  /// Faults of the campaign start uniformly in fastest_mission_s ± window_s / 2 [s].
  double window_s = 0.5;
};

/// The quarter circle at 8 m/s (3 passes), the fastest arc's headline row (camera tilted up 20°,
/// the thrust-limited reference at its smallest margin), orbit_post at 6 m/s on r = 6 m, the
/// slalom at the tilted camera's 10 m/s cap, and gate reach 3 mid-approach; trial `k` of each.
/// `after_fault_s`: how long each flight runs past its fastest point (braking, hover, descent).
std::vector<FastestPointCase> fastestPointCases(const ExperimentOptions& options, int k,
                                                double after_fault_s = 16.0);

}  // namespace pcvpc::experiments
