#include "pcvpc/model/mission.hpp"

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
  p.limits.v_max_mps = mission.speed_mps;
  return p;
}

ArcSpec arcSpec(const MissionSpec& mission, const Vec3& landmark_p_w) {
  const ArcPath& a = mission.arc;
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

std::unique_ptr<Trajectory> makeTrajectory(const MissionSpec& mission, const Vec3& landmark_p_w) {
  if (mission.type != "trajectory") return nullptr;
  if (mission.trajectory == "arc") {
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
