#pragma once
/// @file
/// Gate sequences: the courses slalom_3_gates and loop_4_gates flown as a gate sequence
/// (mission trajectory: gates, the landmark-frame objective), randomised trials (start σ 0.15 m,
/// 3° heading, noise seeds, latencies: success_rate.hpp's randomisation), each judged from truth:
///   - every gate crossed inside its opening, in order (gateCrossings, gate_crossing.hpp);
///   - no crash (the sim's failure bounds, the evaluator's altitude rule);
///   - the current target tag never out of view longer than kMaxBlindS. The current target, as
///     the estimator chooses it (EstimatorParams::target_sequence), judged from truth: tag j until
///     a moment when tag j is out of the true camera view, tag j + 1 in it and tag j nearer than
///     the handover distance; "in view" = the true image of the tag centre inside the image edges.
///     A blind stretch runs from tag j leaving the view to the moment it (or, on a handover,
///     tag j + 1) is in view again; after the last gate nothing is judged.
/// Each course is flown by two vehicles on the same draws: the scenario's (level camera, its own
/// mission: 4 m/s cap) and one with its camera tilted up 20° (as model::tiltedUp) at a 10 m/s cap,
/// thrust margin 4 m/s², which keeps the tag above the opening in view while it pitches into the
/// start's acceleration (the quick form flies the first only).
/// Beside each course: the point-mass bound through the gate centres (course_bound.hpp).

#include <string>
#include <vector>

#include "pcvpc/experiments/evaluator.hpp"
#include "pcvpc/experiments/experiment.hpp"
#include "pcvpc/experiments/gate_crossing.hpp"
#include "pcvpc/runner/trial.hpp"

namespace pcvpc::experiments {

/// Longest the current target may be out of view (the bounded passage through a gate) [s].
constexpr double kMaxBlindS = 1.0;

/// Flight time after the reference passes the last gate [s].
constexpr double kAfterCourseS = 2.0;

/// `scenario` (a gate sequence) flown until kAfterCourseS after its reference's last gate (past
/// it no tag lies ahead: the last target falls behind and the controller's failsafe follows;
/// nothing is judged). Throws params::ConfigError for a mission that is not a gate sequence.
sim::Scenario courseFlight(const sim::Scenario& scenario);

/// The courses of the experiment.
const std::vector<std::string>& gateSequenceCourses();

/// A course in the world, from a scenario with `landmarks` in landmark_order.
struct CourseWorld {
  std::vector<GateGeometry> gates;
  std::vector<model::Vec3> tags_w;  ///< centre of each gate's (first) tag [m]
};
CourseWorld courseWorld(const sim::Scenario& scenario);

/// How a flight of a course went.
struct SequenceJudgement {
  bool success = false;
  bool crashed = false;
  int gates_inside = 0;         ///< gates crossed inside their opening, in order
  double course_time_s = -1.0;  ///< mission start to the last gate's crossing (−1: not flown)
  double blind_s_max = 0.0;     ///< longest stretch with the current target out of view [s]
  double min_fov_margin = 0.0;  ///< min distance of the in-view target to the image edge [-]
  double max_true_fov_violation = 0;  ///< max of the in-view target beyond the FOV constraint [-]
  std::vector<GateCrossing> crossings;
};

/// Judges `track` (truth) of a flight of `scenario`; `crashed`: the flight ended in a failure the
/// sim reports or below the altitude bound. handover_distance_m as the estimator's.
SequenceJudgement judgeSequence(const sim::Scenario& scenario, const std::vector<TrackPoint>& track,
                                const model::CameraMount& mount, const ImageBounds& image,
                                bool crashed, double handover_distance_m);

/// The trials (each course × options.trials, default 20) and the report: summary.json/.md with one
/// row per course, top-view and 3-D path figures. The report returns 0 when every course reaches
/// 95 % success.
Campaign gateSequenceCampaign(const ExperimentOptions& options);

}  // namespace pcvpc::experiments
