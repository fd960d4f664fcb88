#pragma once
/// @file
/// Gate sequences: the courses slalom_3_gates and loop_4_gates flown as a gate sequence
/// (mission trajectory: gates, the landmark-frame objective), randomised trials (start σ 0.15 m,
/// 3° heading, noise seeds, latencies: success_rate.hpp's randomisation), each judged by the flight
/// evaluator as a gate course (MissionKind::kGateCourse, evaluation/gate_course.hpp): every gate
/// crossed inside its opening in order, no crash, the current target out of view only in a
/// passage bounded by EvaluationSpec::max_blind_s. The trials' progress line and the summary count
/// the same verdict.
/// Each course is flown by two vehicles on the same draws: the scenario's (level camera, its own
/// mission: 4 m/s cap) and one with its camera tilted up 20° (as model::tiltedUp) at a 10 m/s cap,
/// thrust margin 4 m/s², which keeps the tag above the opening in view while it pitches into the
/// start's acceleration (the quick form flies the first only).
/// Beside each course: the point-mass bound through the gate centres (course_bound.hpp).

#include <string>
#include <vector>

#include "pcvpc/experiments/experiment.hpp"
#include "pcvpc/runner/trial.hpp"

namespace pcvpc::experiments {

/// Flight time after the reference passes the last gate [s].
constexpr double kAfterCourseS = 2.0;

/// `scenario` (a gate sequence) flown until kAfterCourseS after its reference's last gate (past
/// it no tag lies ahead: the last target falls behind and the controller's failsafe follows;
/// nothing is judged). Throws params::ConfigError for a mission that is not a gate sequence.
sim::Scenario courseFlight(const sim::Scenario& scenario);

/// The courses of the experiment.
const std::vector<std::string>& gateSequenceCourses();

/// The trials (each course × options.trials, default 20) and the report: summary.json/.md with one
/// row per course, top-view and 3-D path figures. The report returns 0 when every course reaches
/// 95 % success.
Campaign gateSequenceCampaign(const ExperimentOptions& options);

}  // namespace pcvpc::experiments
