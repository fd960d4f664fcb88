#pragma once
/// @file
/// Gates at any pose: gate reaching to a gate yawed by ψ ∈ {0, ±15, ±30, ±45}° from the five
/// Table I starts (their positions relative to the gate rotated with it), with the paper's
/// formulation (world-aligned virtual camera, the reference heading mission.gate_yaw_deg = ψ) and
/// with the landmark-frame objective (ocp.landmark_orientation_objective). The goal is d* along
/// the gate normal (runner::GoalFrame::kLandmark) for both; success = within kHoldPositionM of
/// it and the true yaw within kHoldYawDeg of the gate normal over the last kHoldWindowS, having
/// converged within the convergence limit (15 s), plus the paper's rules (tag in every frame).

#include <optional>
#include <vector>

#include "pcvpc/evaluation/evaluator.hpp"
#include "pcvpc/experiments/experiment.hpp"
#include "pcvpc/runner/trial.hpp"

namespace pcvpc::experiments {

constexpr double kHoldPositionM = 0.10;  ///< goal tolerance held over the last window [m]
constexpr double kHoldYawDeg = 2.0;      ///< heading tolerance to the gate normal [deg]
constexpr double kHoldWindowS = 3.0;     ///< the last part of the flight judged [s]

/// The gate yaws of the sweep [deg].
const std::vector<double>& gateYawsDeg();

/// `table_i` with the gate (landmark) yawed by gate_yaw_rad about the vertical through its
/// centre, the start position and heading rotated with it, and the paper's heading reference
/// mission.gate_yaw_deg turned by the same angle (the matching reference heading).
sim::Scenario yawedGate(const sim::Scenario& table_i, double gate_yaw_rad);

/// One flight of `scenario` with the given formulation, judged against the goal on the gate
/// normal. The stack is `base` with ocp.landmark_orientation_objective = landmark_objective.
runner::TrialConfig gatePoseTrial(const runner::StackParams& base, const sim::Scenario& scenario,
                                  bool landmark_objective, std::uint64_t seed);

/// How a gate reach held the goal on the gate normal.
struct GateHold {
  bool success = false;               ///< all of the below and the flight's own success
  /// From which on the error stays < kHoldPositionM; none when it never does [s].
  std::optional<double> time_to_converge_s;
  double max_error_last_m = 0;        ///< max |p − goal| over the last kHoldWindowS [m]
  double max_yaw_error_last_deg = 0;  ///< max |yaw − gate normal| over the last window [deg]
  double final_error_m = 0;           ///< |p − goal| at the end [m]
};
/// Judges `track` against `goal_p_w` and the gate normal's heading `goal_yaw_rad` with the
/// tolerances above; `flight_success` is FlightSummary::success of the flight.
GateHold judgeGateHold(const std::vector<evaluation::TrackPoint>& track,
                       const model::Vec3& goal_p_w, double goal_yaw_rad,
                       double converge_time_limit_s, bool flight_success);
/// judgeGateHold of a flown trial (goal and gate normal from its scenario).
GateHold judgeGateHold(const runner::TrialConfig& config, const runner::TrialOutcome& outcome);

/// The sweep (every gate yaw × the five Table I starts × both formulations; --quick: ±30° only),
/// one row per flight, and a report whose check is: every landmark-frame flight succeeds.
Campaign gateAnyPoseCampaign(const ExperimentOptions& options);

}  // namespace pcvpc::experiments
