#include "pcvpc/controller/reference_generator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "pcvpc/model/bearing.hpp"
#include "pcvpc/model/mission.hpp"

namespace pcvpc::controller {
namespace {

Quat levelWithYaw(double yaw) { return Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ())); }

/// [p]_z, or NaN when p is at or behind the image plane (where [·]_z divides by ~0 or flips).
Vec2 imageInFront(const Vec3& p_c) {
  if (!(p_c.z() > ReferenceGenerator::kMinBearingZ * p_c.norm())) {
    return Vec2::Constant(std::numeric_limits<double>::quiet_NaN());
  }
  return model::homogeneous(p_c);
}

bool finite(const HorizonReference& r, int k) {
  return r.s_star[k].allFinite() && std::isfinite(r.d_star[k]) && r.v_star[k].allFinite() &&
         r.q_star[k].coeffs().allFinite() && r.u_star[k].allFinite();
}

}  // namespace

ReferenceGenerator::ReferenceGenerator(const MissionParams& mission,
                                       const model::CameraMount& mount, double gravity)
    : mission_(mission), mount_(mount), gravity_(gravity) {
  mount_.q_bc.normalize();
  if (mission.type == "gate_reach") {
    type_ = 0;
    s_const_ = mission.s_star;
    d_const_ = mission.d_star_m;
    q_const_ = levelWithYaw(mission.gate_yaw_rad);
  } else if (mission.type == "trajectory") {
    type_ = 1;
    // The path relative to the landmark: the controller's origin is the landmark centre.
    trajectory_ = model::makeTrajectory(mission, Vec3::Zero());
    course_ = model::courseGates(mission);
    const auto& lim = mission.reference_limits;
    const model::TrajectoryDemand d = model::demandOf(*trajectory_, lim.drag_per_s, gravity_, 1e-3);
    ProfileCheck& c = profile_check_;
    c.required_thrust_m_s2 = d.max_thrust_m_s2;
    c.available_thrust_m_s2 = lim.thrust_max_m_s2 - mission.thrust_margin_m_s2;
    c.thrust_excess_m_s2 = std::max(0.0, c.required_thrust_m_s2 - c.available_thrust_m_s2);
    c.required_yaw_rate_rad_s = d.max_yaw_rate_rad_s;
    c.at_time_s = d.at_time_s;
    c.infeasible = c.thrust_excess_m_s2 > kProfileTolerance ||
                   c.required_yaw_rate_rad_s > lim.yaw_rate_max_rad_s + kProfileTolerance;
  } else if (mission.type == "reference_image") {
    type_ = 2;
    s_const_ = virtualImageOfBearing(mission.ref_bearing_c.normalized(), mission.ref_q_wb, mount_);
    d_const_ = mission.ref_distance_m;
    q_const_ = levelWithYaw(model::yawOf(mission.ref_q_wb.normalized()));
  } else {
    throw std::invalid_argument("unknown mission type '" + mission.type + "'");
  }
}

double ReferenceGenerator::gateNormalYaw(const Quat& q_wl) {
  const Vec3 z_l = q_wl.normalized() * Vec3::UnitZ();
  return std::atan2(z_l.y(), z_l.x());
}

void ReferenceGenerator::setFieldOfView(const Vec2& s_min, const Vec2& s_max, double n_z_min) {
  fov_s_min_ = s_min;
  fov_s_max_ = s_max;
  fov_n_z_min_ = n_z_min;
}

void ReferenceGenerator::setTarget(int index) {
  if (index < 0 || index >= static_cast<int>(course_.size()) || index == target_) return;
  target_ = index;
  has_frame_ = false;
  yaw_correction_ = 0.0;
}

int ReferenceGenerator::courseIndexOfTag(int tag_id) const {
  for (std::size_t i = 0; i < course_.size(); ++i) {
    if (course_[i].tag_id == tag_id) return static_cast<int>(i);
  }
  return -1;
}

Vec3 ReferenceGenerator::targetOffset() const {
  return course_.empty() ? Vec3::Zero() : course_[static_cast<std::size_t>(target_)].tag_p_l;
}

void ReferenceGenerator::setLandmarkFrame(const Quat& q_wl) {
  if (!course_.empty()) {
    const double d =
        gateNormalYaw(q_wl) - gateNormalYaw(course_[static_cast<std::size_t>(target_)].q_wt);
    yaw_correction_ = std::atan2(std::sin(d), std::cos(d));
    has_frame_ = true;
    return;
  }
  if (type_ != 0) return;
  q_const_ = levelWithYaw(gateNormalYaw(q_wl));
}

std::string ReferenceGenerator::profileWarning() const {
  const ProfileCheck& c = profile_check_;
  if (!c.infeasible) return "";
  std::ostringstream o;
  o.precision(3);
  o << "the " << mission_.speed_profile << " reference at " << mission_.speed_mps
    << " m/s is infeasible: it needs " << c.required_thrust_m_s2
    << " m/s² of specific thrust (drag included) at t = " << c.at_time_s << " s, "
    << c.thrust_excess_m_s2 << " m/s² above thrust_max − margin = " << c.available_thrust_m_s2
    << " m/s²; heading rate " << c.required_yaw_rate_rad_s << " rad/s (bound "
    << mission_.reference_limits.yaw_rate_max_rad_s
    << "). mission.speed_profile: thrust_limited flies the fastest feasible one";
  return o.str();
}

Quat ReferenceGenerator::attitudeFromAcceleration(const Vec3& a_w, double yaw, double gravity) {
  Vec3 z_b = a_w + Vec3(0.0, 0.0, gravity);  // thrust direction: a − g_w
  if (z_b.norm() < 1e-6) z_b = Vec3::UnitZ();
  z_b.normalize();
  // ZYX convention (heading = yawOf): body x lies in the vertical plane of the heading h, so it is
  // perpendicular to m = e_z × h and to z_b.
  const Vec3 h(std::cos(yaw), std::sin(yaw), 0.0);
  const Vec3 m = Vec3::UnitZ().cross(h);
  Vec3 x_b = m.cross(z_b);
  if (x_b.norm() < 1e-6) x_b = h;  // thrust along ±m (sideways, horizontal): no unique answer
  x_b.normalize();
  const Vec3 y_b = z_b.cross(x_b);
  model::Mat3 R;
  R << x_b, y_b, z_b;
  return Quat(R).normalized();
}

bool ReferenceGenerator::virtualCameraFeature(const Vec3& p_w, const Vec3& landmark_p_w,
                                              const model::CameraMount& mount, Vec2* s_star,
                                              double* d_star) {
  // Identity body attitude: B = W, so p_c* = q_bc⁻¹ ⊙ (p_l − p − p_b^{cb}).
  const Vec3 p_c = mount.q_bc.normalized().conjugate() * (landmark_p_w - p_w - mount.p_cb_b);
  *d_star = p_c.norm();
  *s_star = imageInFront(p_c);
  return s_star->allFinite();
}

Vec2 ReferenceGenerator::virtualImageOfBearing(const Vec3& n_c, const Quat& q_wb,
                                               const model::CameraMount& mount) {
  const Quat q_bc = mount.q_bc.normalized();
  const Vec3 n_w = q_wb.normalized() * (q_bc * n_c);
  return imageInFront(q_bc.conjugate() * n_w);
}

bool ReferenceGenerator::gateNode(const model::TrajectorySample& smp, int k,
                                  HorizonReference* out) const {
  const model::CourseGate& tag = course_[static_cast<std::size_t>(target_)];
  // The camera of the reference pose (map frame) and its line of sight to the target tag.
  const Quat q_map = attitudeFromAcceleration(smp.a_w, smp.yaw, gravity_);
  const Vec3 b = tag.tag_p_l - (smp.p_w + q_map * mount_.p_cb_b);
  out->d_star[k] = b.norm();
  if (has_frame_) {
    out->s_star[k] = imageInFront(tag.q_wt.conjugate() * b);
  } else {
    virtualCameraFeature(smp.p_w, tag.tag_p_l, mount_, &out->s_star[k], &out->d_star[k]);
  }
  // Blind where the reference's own camera has the tag outside the shrunk FOV in a passage.
  const Vec3 n_c = (mount_.q_bc.conjugate() * (q_map.conjugate() * b)).normalized();
  const double m = mission_.fov_release_margin;
  bool visible = n_c.z() > fov_n_z_min_ + m;
  if (visible) {
    const Vec2 sc(n_c.x() / n_c.z(), n_c.y() / n_c.z());
    visible = (sc.array() <= fov_s_max_.array() - m).all() &&
              (sc.array() >= fov_s_min_.array() + m).all();
  }
  visible = visible && out->s_star[k].allFinite();
  // Only a gate's passage is flown blind: near the tag, or past the gate's plane.
  const bool passage = b.norm() < mission_.blind_distance_m ||
                       (smp.p_w - tag.p_l).dot(tag.q_wl * Vec3::UnitZ()) >= 0.0;
  if (!visible && !passage) visible = out->s_star[k].allFinite();
  out->blind[k] = !visible;
  if (!visible) out->s_star[k].setZero();
  // World quantities in the estimated world of the tag's frame (δψ = 0 without it).
  const Eigen::AngleAxisd turn(yaw_correction_, Vec3::UnitZ());
  const Vec3 a_w = turn * smp.a_w;
  const double yaw = smp.yaw + yaw_correction_;
  out->v_star[k] = turn * smp.v_w;
  const Quat q = attitudeFromAcceleration(a_w, yaw, gravity_);
  out->q_star[k] = q;
  const Vec3 thrust = a_w + Vec3(0.0, 0.0, gravity_);
  out->u_star[k] << thrust.norm(), q.conjugate() * Vec3(0.0, 0.0, smp.yaw_rate);
  return finite(*out, k);
}

Quat ReferenceGenerator::virtualCameraFrame(double mission_time_s) const {
  const Quat q_bc = mount_.q_bc.normalized();
  if (!heading_virtual_camera_) return q_bc;
  const double t0 = std::max(0.0, mission_time_s);
  if (!std::isfinite(t0)) return q_bc;
  return (levelWithYaw(trajectory_->sample(t0).yaw) * q_bc).normalized();
}

bool ReferenceGenerator::generate(const model::TimeScale& mission_clock, int horizon, double dt_s,
                                  HorizonReference* out) const {
  const int nodes = std::clamp(horizon, 1, kMaxHorizon) + 1;
  out->num_nodes = nodes;
  const double mission_time_s = mission_clock.s0;
  model::TimeScale clock = mission_clock;
  clock.s0 = std::max(0.0, mission_time_s);
  bool usable = std::isfinite(clock.s0) && std::isfinite(clock.rate0) &&
                std::isfinite(clock.rate_dot);
  // The heading camera: a body level with the horizon's first reference heading.
  const Quat q_wv = virtualCameraFrame(mission_time_s);
  const Quat q_wh = (q_wv * mount_.q_bc.normalized().conjugate()).normalized();
  for (int k = 0; k < nodes; ++k) {
    out->blind[k] = false;
    if (!course_.empty()) {
      usable = gateNode(model::sampleScaled(*trajectory_, clock, k * dt_s), k, out) && usable;
      continue;
    }
    if (type_ != 1) {
      out->s_star[k] = s_const_;
      out->d_star[k] = d_const_;
      out->v_star[k].setZero();
      out->q_star[k] = q_const_;
      out->u_star[k] << gravity_, 0.0, 0.0, 0.0;
      usable = usable && finite(*out, k);
      continue;
    }
    const model::TrajectorySample smp = model::sampleScaled(*trajectory_, clock, k * dt_s);
    if (heading_virtual_camera_) {
      const Vec3 p_v = q_wv.conjugate() * (-smp.p_w - q_wh * mount_.p_cb_b);
      out->d_star[k] = p_v.norm();
      out->s_star[k] = imageInFront(p_v);
    } else {
      virtualCameraFeature(smp.p_w, Vec3::Zero(), mount_, &out->s_star[k], &out->d_star[k]);
    }
    out->v_star[k] = smp.v_w;
    const Quat q = attitudeFromAcceleration(smp.a_w, smp.yaw, gravity_);
    out->q_star[k] = q;
    const Vec3 thrust = smp.a_w + Vec3(0.0, 0.0, gravity_);
    out->u_star[k] << thrust.norm(), q.conjugate() * Vec3(0.0, 0.0, smp.yaw_rate);
    usable = usable && finite(*out, k);
  }
  return usable;
}

}  // namespace pcvpc::controller
