#include "pcvpc/model/mission.hpp"

#include <stdexcept>

#include "pcvpc/model/gate_course.hpp"

namespace pcvpc::model {

ProfileSpec profileSpec(const MissionSpec& mission) {
  ProfileSpec p;
  p.kind = mission.speed_profile == "thrust_limited" ? ProfileSpec::Kind::kThrustLimited
                                                     : ProfileSpec::Kind::kTrapezoid;
  p.limits.thrust_max_m_s2 = mission.reference_limits.thrust_max_m_s2;
  p.limits.margin_m_s2 = mission.thrust_margin_m_s2;
  p.limits.drag_per_s = mission.reference_limits.drag_per_s;
  p.limits.yaw_rate_max_rad_s = mission.reference_limits.yaw_rate_max_rad_s;
  p.limits.landmark_elevation_max_rad = mission.reference_limits.landmark_elevation_max_rad;
  p.limits.tilt_rate_max_rad_s = mission.reference_limits.tilt_rate_max_rad_s;
  p.limits.v_max_mps = mission.speed_mps;
  return p;
}

ArcPath orbitArc(const MissionSpec& mission) {
  ArcPath a;
  a.centre_l = Vec2::Zero();
  a.height_m = mission.orbit_height_m;
  a.radius_m = mission.orbit_radius_m;
  a.phi_start_rad = mission.orbit_start_rad;
  const double sweep = 2.0 * M_PI * mission.orbit_turns;
  a.phi_end_rad = a.phi_start_rad + (mission.orbit_direction == "clockwise" ? -sweep : sweep);
  a.heading = "landmark";
  return a;
}

ArcSpec arcSpec(const MissionSpec& mission, const Vec3& landmark_p_w) {
  const ArcPath a = mission.trajectory == "orbit" ? orbitArc(mission) : mission.arc;
  ArcSpec s;
  s.centre_w = landmark_p_w + Vec3(a.centre_l.x(), a.centre_l.y(), a.height_m);
  s.radius_m = a.radius_m;
  s.phi_start_rad = a.phi_start_rad;
  s.phi_end_rad = a.phi_end_rad;
  s.v_max_mps = mission.speed_mps;
  s.ramp_fraction = mission.ramp_fraction;
  s.profile = profileSpec(mission);
  s.passes = mission.passes;
  s.yaw_mode = a.heading == "fixed" ? YawMode::kFixed : YawMode::kTowardsPoint;
  s.yaw_target_w = landmark_p_w;
  s.fixed_yaw_rad = a.heading_rad;
  return s;
}

std::vector<CourseGate> courseGates(const MissionSpec& mission) {
  std::vector<CourseGate> out;
  if (mission.type != "trajectory" || mission.trajectory != "gates") return out;
  const auto& g = mission.course_gates_l;
  const auto& t = mission.course_tags_l;
  const std::size_t n = mission.course_tag_ids.size();
  if (g.size() != 7 * n || t.size() != 7 * n) {
    throw std::invalid_argument("course_gates_l, course_tags_l and course_tag_ids disagree");
  }
  for (std::size_t i = 0; i < n; ++i) {
    CourseGate c;
    c.p_l = Vec3(g[7 * i], g[7 * i + 1], g[7 * i + 2]);
    c.q_wl = Quat(g[7 * i + 3], g[7 * i + 4], g[7 * i + 5], g[7 * i + 6]).normalized();
    c.tag_id = mission.course_tag_ids[i];
    c.tag_p_l = Vec3(t[7 * i], t[7 * i + 1], t[7 * i + 2]);
    c.q_wt = Quat(t[7 * i + 3], t[7 * i + 4], t[7 * i + 5], t[7 * i + 6]).normalized();
    out.push_back(c);
  }
  return out;
}

std::unique_ptr<Trajectory> makeTrajectory(const MissionSpec& mission, const Vec3& landmark_p_w) {
  if (mission.type != "trajectory") return nullptr;
  if (mission.trajectory == "gates") {
    const std::vector<CourseGate> gates = courseGates(mission);
    if (gates.empty()) throw std::invalid_argument("trajectory: gates needs a course (no gates)");
    GateCourseSpec spec;
    spec.start_w = landmark_p_w + mission.course_start_l;
    for (const CourseGate& c : gates) {
      spec.gate_centres_w.push_back(landmark_p_w + c.p_l);
      spec.gate_normals_w.push_back(c.q_wl * Vec3::UnitZ());
    }
    spec.exit_m = mission.gate_exit_m;
    spec.heading_lookahead_m = mission.heading_lookahead_m;
    spec.v_max_mps = mission.speed_mps;
    spec.ramp_fraction = mission.ramp_fraction;
    spec.profile = profileSpec(mission);
    return std::make_unique<GateCourseTrajectory>(spec);
  }
  if (mission.trajectory == "arc" || mission.trajectory == "orbit") {
    return std::make_unique<ArcTrajectory>(arcSpec(mission, landmark_p_w));
  }
  WaypointSpec spec;
  for (std::size_t i = 0; i + 2 < mission.waypoints_l.size(); i += 3) {
    spec.points_w.push_back(landmark_p_w + Vec3(mission.waypoints_l[i], mission.waypoints_l[i + 1],
                                                mission.waypoints_l[i + 2]));
  }
  spec.v_max_mps = mission.speed_mps;
  spec.ramp_fraction = mission.ramp_fraction;
  spec.profile = profileSpec(mission);
  spec.yaw_mode = YawMode::kTowardsPoint;
  spec.yaw_target_w = landmark_p_w;
  return std::make_unique<WaypointTrajectory>(spec);
}

}  // namespace pcvpc::model
