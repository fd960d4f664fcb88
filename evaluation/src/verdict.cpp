#include "pcvpc/evaluation/verdict.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

namespace pcvpc::evaluation {

std::string text(const std::optional<double>& v, int decimals) {
  if (!v || !std::isfinite(*v)) return "n/a";
  std::ostringstream o;
  o << std::fixed << std::setprecision(decimals) << *v;
  return o.str();
}

namespace {

std::string tracking(const FlightSummary& s) {
  return "tracking RMSE " + text(s.tracking_rmse_m) + " m, max " + text(s.tracking_max_m) + " m";
}

/// What a successful flight's verdict rests on, by mission kind.
std::string grounds(const FlightSummary& s) {
  switch (s.kind) {
    case MissionKind::kGateReach:
      return "converged in " + text(s.time_to_converge_s) + " s (final error " +
             text(s.final_position_error_m) + " m, average speed " + text(s.average_speed_mps) +
             " m/s)";
    case MissionKind::kTrajectory:
      return tracking(s);
    case MissionKind::kOrbit:
      return tracking(s) + "; landmark lost at most " + text(s.tag_lost_longest_s) + " s";
    case MissionKind::kGateCourse: {
      std::string margins;
      for (const GateCrossing& c : s.crossings) {
        margins += (margins.empty() ? "" : ", ") + text(c.margin_m);
      }
      return std::to_string(s.gates_inside) + " of " + std::to_string(s.gates) +
             " gates crossed inside their openings (margins " + margins + " m) in " +
             text(s.course_time_s) + " s; current target out of view at most " +
             text(s.blind_s_max) + " s";
    }
  }
  return "";
}

}  // namespace

std::string summaryText(const FlightSummary& s) {
  const auto t3 = [](const std::optional<double>& v) { return text(v, 3); };
  std::ostringstream o;
  o << "  duration " << t3(s.duration_s) << " s, frames " << s.frames << ", detections "
    << s.detections << "\n";
  if (s.kind == MissionKind::kGateReach) {
    o << "  time to converge " << t3(s.time_to_converge_s) << " s, final position error "
      << t3(s.final_position_error_m) << " m, average speed " << t3(s.average_speed_mps)
      << " m/s\n";
  } else {
    o << "  tracking RMSE " << t3(s.tracking_rmse_m) << " m, max " << t3(s.tracking_max_m) << " m"
      << (s.kind == MissionKind::kGateCourse ? " (reported, not judged)" : "") << "\n";
  }
  if (s.kind == MissionKind::kGateCourse) {
    o << "  gates crossed inside their openings in order: " << s.gates_inside << " of " << s.gates
      << " (margins";
    for (const GateCrossing& c : s.crossings) o << " " << t3(c.margin_m);
    o << " m), course time " << t3(s.course_time_s) << " s, current target out of view at most "
      << t3(s.blind_s_max) << " s\n";
  }
  o << "  min FOV margin: plan " << t3(s.min_plan_fov_margin) << ", true "
    << t3(s.min_true_fov_margin) << "; true feature beyond the FOV constraint by at most "
    << t3(s.max_true_fov_violation) << "\n"
    << "  tag lost total " << t3(s.tag_lost_total_s) << " s, longest " << t3(s.tag_lost_longest_s)
    << " s" << (s.kind == MissionKind::kGateCourse ? " (reported, not judged)" : "") << "\n"
    << "  solve p50 " << t3(s.solve_p50_ms) << " ms, p99 " << t3(s.solve_p99_ms) << " ms, max "
    << t3(s.solve_max_ms) << " ms; solver failures " << s.solver_failures << "; failsafe commands "
    << s.failsafe_commands << "\n"
    << "  max altitude change " << t3(s.max_altitude_change_m) << " m, max tilt "
    << text(s.max_tilt_deg, 1) << " deg\n";
  return o.str();
}

std::string verdictLine(const FlightSummary& s) {
  return s.scenario + ": " + (s.success ? "SUCCESS — " + grounds(s) : "FAILED — " + s.reason);
}

}  // namespace pcvpc::evaluation
