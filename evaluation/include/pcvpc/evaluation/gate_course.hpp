#pragma once
/// @file
/// A gate course (mission trajectory: gates) judged from the truth track, the rules of
/// MissionKind::kGateCourse:
///   - every gate crossed inside its opening, in order (gateCrossings, gate_crossing.hpp);
///   - no crash (the sim's failure bounds; the altitude bound up to the end of the course);
///   - the current target tag never out of view longer than EvaluationSpec::max_blind_s. The
///     current target as the estimator chooses it (EstimatorParams::target_sequence), judged from
///     truth: tag j until a moment when tag j is out of the true camera view, tag j + 1 in it and
///     tag j nearer than the handover distance; "in view" = the true image of the tag centre
///     inside the image edges. A blind stretch runs from tag j leaving the view to the moment it
///     (or, on a handover, tag j + 1) is in view again; after the last gate nothing is judged.

#include <optional>
#include <vector>

#include "pcvpc/evaluation/evaluator.hpp"
#include "pcvpc/evaluation/gate_crossing.hpp"
#include "pcvpc/sim/scenario.hpp"

namespace pcvpc::evaluation {

/// A course in the world: the gates of a scenario's landmarks in landmark_order (landmarks
/// without a gate or a tag are skipped).
struct CourseWorld {
  std::vector<GateGeometry> gates;
  std::vector<model::Vec3> tags_w;  ///< centre of each gate's (first) tag [m]
};
CourseWorld courseWorld(const sim::Scenario& scenario);

/// How a flight of a gate course went.
struct CourseJudgement {
  std::vector<GateCrossing> crossings;  ///< one per gate attempted, in course order
  int gates_inside = 0;                 ///< crossed inside their opening, in order, until a miss
  bool flown = false;                   ///< every gate crossed inside its opening, in order
  /// End of the judged part: the last gate's crossing when flown, else the track's end
  /// (evaluator time) [s].
  double t_end_s = 0.0;
  std::optional<double> course_time_s;  ///< mission start to the last gate's crossing [s]
  /// Longest stretch with the current target out of view, mission start to t_end_s; none when no
  /// truth sample lies in between [s].
  std::optional<double> blind_s_max;
  double judged_blind_s_max = 0.0;  ///< its longest part outside EvaluationSpec::excused [s]
  /// Lowest altitude up to t_end_s outside the excused windows; none when there is no such
  /// sample [m].
  std::optional<double> min_altitude_m;
  /// The in-view current target on the approaches (farther than the handover distance): min
  /// distance to the image edge and max excess over the FOV constraint [-].
  std::optional<double> min_fov_margin, max_true_fov_violation;
  std::optional<double> mean_abs_s;  ///< mean |s| of the current target while in view [-]
};

/// Judges `track` (truth, in time order) by the gate-course fields of `spec` (gates,
/// gate_tags_w, camera_mount, image, handover_distance_m, excused).
CourseJudgement judgeCourse(const std::vector<TrackPoint>& track, const EvaluationSpec& spec);

}  // namespace pcvpc::evaluation
