#pragma once
/// @file
/// One flight of the whole stack (sim → perception → estimator → controller) on the lockstep
/// runner, from a named mission, with evaluation. Experiments run many of these in parallel
/// threads (every object is per trial; nothing is shared).

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "pcvpc/controller/controller_params.hpp"
#include "pcvpc/estimator/estimator_params.hpp"
#include "pcvpc/experiments/evaluator.hpp"
#include "pcvpc/perception/perception_params.hpp"
#include "pcvpc/runner/lockstep.hpp"
#include "pcvpc/sim/scenario.hpp"
#include "pcvpc/sim/sim_params.hpp"

namespace pcvpc::runner {

/// Parameters of every component, one YAML file with a section per component
/// (`sim:`, `perception:`, `estimator:`, `controller:`, `lockstep:`), all optional.
struct StackParams {
  sim::SimParams sim;
  perception::PerceptionParams perception;
  estimator::EstimatorParams estimator;
  controller::ControllerParams controller;
  LockstepParams lockstep;
  void load(params::ParamReader& r);
};

/// A named mission: the plant's scenario, the controller's mission and how success is judged.
/// Names: gate_reach_1 … gate_reach_5 (Table I), quarter_circle, circle_fixed_heading.
struct Mission {
  sim::Scenario scenario;
  controller::MissionParams mission;
  experiments::EvaluationSpec eval;
};
/// Builds a named mission at peak speed `speed_mps` with `passes` passes (trajectory missions).
/// Throws std::invalid_argument for an unknown name.
Mission makeMission(const std::string& name, double speed_mps, int passes,
                    const model::CameraMount& mount = model::CameraMount());

/// The controller params for a runner that models compute time as input delay (the lockstep
/// runner, log replay): the node then already solves at the time its output appears, so the
/// real-time solve-time prediction is turned off (it would count the solve twice, and reading the
/// wall clock would make runs differ).
controller::ControllerParams withModelledLatency(controller::ControllerParams params);

/// Builds the node that replaces the PCVPC controller in a trial (baselines); it receives the
/// controller params with the mission filled in.
using ControllerFactory =
    std::function<std::unique_ptr<transport::Node>(const controller::ControllerParams&)>;

struct TrialConfig {
  StackParams stack;
  ControllerFactory controller_factory;  ///< empty: the PCVPC controller
  Mission mission;
  std::uint64_t seed = 1;  ///< sensor/render noise seed (scenario seed)
  std::string log_path;    ///< when set, every message is written to this LCM log
};

struct TrialOutcome {
  experiments::FlightSummary summary;
  std::shared_ptr<experiments::FlightEvaluator> evaluator;  ///< full tracks, for plots
  double sim_time_s = 0;                                    ///< simulated time [s]
  double wall_time_s = 0;                                   ///< wall time of the run [s]
  std::int64_t controller_solves = 0;
};

/// Runs one trial to the end of its scenario.
TrialOutcome runTrial(const TrialConfig& config);

}  // namespace pcvpc::runner
