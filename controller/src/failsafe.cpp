#include "pcvpc/controller/failsafe.hpp"

#include <algorithm>
#include <cmath>

#include "pcvpc/controller/reference_generator.hpp"

namespace pcvpc::controller {

FailsafeLaw::FailsafeLaw(const FailsafeParams& params, const OcpParams& bounds, double gravity)
    : params_(params), bounds_(bounds), gravity_(gravity) {}

model::Input FailsafeLaw::hover() const {
  model::Input u;
  u << std::clamp(gravity_, bounds_.thrust_min_m_s2, bounds_.thrust_max_m_s2), 0.0, 0.0, 0.0;
  return u;
}

model::Input FailsafeLaw::command(const Vec3& v_w, const model::Quat& q_wb_in) const {
  if (!v_w.allFinite() || !q_wb_in.coeffs().allFinite() || q_wb_in.norm() < 1e-6) return hover();
  const model::Quat q_wb = q_wb_in.normalized();
  Vec3 a = -params_.k_v_per_s * v_w;
  const double a_h = a.head<2>().norm();
  if (a_h > params_.max_accel_m_s2) a.head<2>() *= params_.max_accel_m_s2 / a_h;
  a.z() = std::clamp(a.z(), -params_.max_accel_m_s2, params_.max_accel_m_s2);
  const model::Quat q_des =
      ReferenceGenerator::attitudeFromAcceleration(a, model::yawOf(q_wb), gravity_);
  const Vec3 z_b = q_wb * Vec3::UnitZ();
  // Keep the vertical thrust component; never divide by a near-horizontal body axis.
  const double c = (a.z() + gravity_) / std::max(z_b.z(), 0.5);
  const Vec3 omega = -params_.k_att_per_s * model::quatErrorVector(q_wb, q_des);
  model::Input u;
  u << std::clamp(c, bounds_.thrust_min_m_s2, bounds_.thrust_max_m_s2),
      omega.cwiseMax(-bounds_.omega_max_rad_s).cwiseMin(bounds_.omega_max_rad_s);
  return u;
}

model::Input FailsafeLaw::forAge(double age_s, const Vec3& v_w, const model::Quat& q_wb) const {
  return age_s <= params_.max_estimate_age_s ? command(v_w, q_wb) : hover();
}

void FailsafeLaw::fill(const model::Input& u_in, std::int8_t mode, control_cmd_t* cmd) const {
  model::Input u = u_in;
  if (!u.allFinite()) {
    u = hover();
    mode = control_cmd_t::MODE_FAILSAFE;
  }
  cmd->thrust = u[0];
  for (int i = 0; i < 3; ++i) cmd->omega_b[i] = u[1 + i];
  cmd->mode = mode;
}

}  // namespace pcvpc::controller
