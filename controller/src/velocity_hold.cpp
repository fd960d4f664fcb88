#include "pcvpc/controller/velocity_hold.hpp"

#include <algorithm>
#include <cmath>

namespace pcvpc::controller {

const char* toString(HoldPhase phase) {
  switch (phase) {
    case HoldPhase::kNone:
      return "none";
    case HoldPhase::kBrake:
      return "brake";
    case HoldPhase::kHover:
      return "hover";
    case HoldPhase::kDescend:
      return "descend";
    case HoldPhase::kLanded:
      return "landed";
  }
  return "unknown";  // unreachable: every enumerator is handled above
}

VelocityHold::VelocityHold(const FailsafeParams& params, const OcpParams& bounds, double gravity)
    : p_(params),
      thrust_min_(bounds.thrust_min_m_s2),
      thrust_max_(bounds.collectiveMax()),
      omega_max_(bounds.omega_max_rad_s),
      g_(gravity) {
  u_ << std::clamp(g_, thrust_min_, thrust_max_), 0.0, 0.0, 0.0;
}

double VelocityHold::brakeDecel() const {
  const double f_z = std::clamp(g_, thrust_min_, thrust_max_);
  const double tilt = p_.brake_max_tilt_deg * M_PI / 180.0;
  return std::min({p_.brake_decel_m_s2, f_z * std::tan(tilt),
                   std::sqrt(std::max(0.0, thrust_max_ * thrust_max_ - f_z * f_z))});
}

HoldSetpoint VelocityHold::law(const Vec3& v_sp_w, double yaw_rad, const Vec3& v_w,
                               const model::Quat& q_wb_in) const {
  HoldSetpoint s;
  // Horizontal: a_h = −k (v_h − v*_h), saturated at the brake deceleration.
  Vec2 a_h = -p_.velocity_gain_1_s * (v_w.head<2>() - v_sp_w.head<2>());
  if (a_h.norm() > p_.brake_decel_m_s2) a_h *= p_.brake_decel_m_s2 / a_h.norm();
  // Vertical first: f_z = g + k_z (v*_z − v_z) within the thrust bounds.
  const double f_z = std::clamp(g_ + p_.vertical_speed_gain_1_s * (v_sp_w.z() - v_w.z()),
                                thrust_min_, thrust_max_);
  // Then the horizontal part within the tilt bound and what the thrust bound leaves.
  const double tilt = p_.brake_max_tilt_deg * M_PI / 180.0;
  const double f_h_max = std::min(f_z * std::tan(tilt),
                                  std::sqrt(std::max(0.0, thrust_max_ * thrust_max_ - f_z * f_z)));
  if (a_h.norm() > f_h_max) a_h *= f_h_max / a_h.norm();
  s.f_w = Vec3(a_h.x(), a_h.y(), f_z);
  s.a_w = s.f_w - Vec3(0.0, 0.0, g_);
  const double c = s.f_w.norm();  // in [c_min, c_max'] by construction (f_z ≥ c_min > 0)
  // Desired attitude: z_B along f_w, x_B in the vertical plane of the held heading (so its ZYX
  // yaw is the heading): x_d ⊥ y_c = (−sin ψ, cos ψ, 0).
  const Vec3 z_d = s.f_w / c;
  const Vec3 y_c(-std::sin(yaw_rad), std::cos(yaw_rad), 0.0);
  const Vec3 x_d = y_c.cross(z_d).normalized();  // |y_c × z_d| ≥ cos θ_max > 0
  const Vec3 y_d = z_d.cross(x_d);
  model::Mat3 r_wd;
  r_wd.col(0) = x_d;
  r_wd.col(1) = y_d;
  r_wd.col(2) = z_d;
  s.q_d = model::Quat(r_wd).normalized();
  // Body rates from the attitude error, in B: ω = K ⊙ 2 vec(q_wb⁻¹ ⊗ q_d), w ≥ 0.
  const model::Quat q_wb = q_wb_in.normalized();
  const Vec3 err_b = model::quatErrorVector(s.q_d, q_wb);
  const Vec3 omega =
      p_.attitude_gain_1_s.cwiseProduct(err_b).cwiseMax(-omega_max_).cwiseMin(omega_max_);
  s.u << c, omega;
  return s;
}

Vec3 VelocityHold::velocitySetpoint() const {
  return phase_ == HoldPhase::kDescend ? Vec3(0.0, 0.0, -p_.descent_mps) : Vec3::Zero();
}

void VelocityHold::enter(HoldPhase phase, std::int64_t now_utime) {
  phase_ = phase;
  phase_start_utime_ = now_utime;
  touchdown_candidate_ = false;
}

void VelocityHold::engage(std::int64_t now_utime, const Vec3& v_w, const model::Quat& q_wb) {
  engage_utime_ = now_utime;
  entry_speed_mps_ = v_w.allFinite() ? v_w.head<2>().norm() : 0.0;
  yaw_rad_ = q_wb.coeffs().allFinite() ? model::yawOf(q_wb.normalized()) : 0.0;
  enter(HoldPhase::kBrake, now_utime);
  if (v_w.allFinite() && q_wb.coeffs().allFinite() && q_wb.norm() > 1e-9) {
    const HoldSetpoint s = law(Vec3::Zero(), yaw_rad_, v_w, q_wb);
    if (s.u.allFinite()) u_ = s.u;
  }
}

void VelocityHold::disengage() { enter(HoldPhase::kNone, 0); }

const model::Input& VelocityHold::update(std::int64_t now_utime, const Vec3& v_w,
                                         const model::Quat& q_wb) {
  if (!engaged() || !v_w.allFinite() || !q_wb.coeffs().allFinite() || q_wb.norm() < 1e-9) {
    return u_;
  }
  const double in_phase_s = 1e-6 * static_cast<double>(now_utime - phase_start_utime_);
  switch (phase_) {
    case HoldPhase::kBrake: {
      const double since_s = 1e-6 * static_cast<double>(now_utime - engage_utime_);
      const double timeout_s = entry_speed_mps_ / brakeDecel() + 5.0 / p_.velocity_gain_1_s;
      if (v_w.head<2>().norm() <= p_.stop_speed_mps || since_s >= timeout_s) {
        enter(HoldPhase::kHover, now_utime);
      }
      break;
    }
    case HoldPhase::kHover:
      if (in_phase_s >= p_.hover_s) enter(HoldPhase::kDescend, now_utime);
      break;
    case HoldPhase::kDescend: {
      const bool settled = in_phase_s >= 3.0 / p_.vertical_speed_gain_1_s;
      const bool stopped = v_w.z() > -0.3 * p_.descent_mps;
      if (!(settled && stopped)) {
        touchdown_candidate_ = false;
      } else if (!touchdown_candidate_) {
        touchdown_candidate_ = true;
        touchdown_since_utime_ = now_utime;
      }
      if (touchdown_candidate_ &&
          1e-6 * static_cast<double>(now_utime - touchdown_since_utime_) >= p_.landed_time_s) {
        enter(HoldPhase::kLanded, now_utime);
      }
      break;
    }
    case HoldPhase::kLanded:
    case HoldPhase::kNone:
      break;
  }
  if (phase_ == HoldPhase::kLanded) {
    u_ << thrust_min_, 0.0, 0.0, 0.0;  // rotors idle on the ground
    return u_;
  }
  const HoldSetpoint s = law(velocitySetpoint(), yaw_rad_, v_w, q_wb);
  if (s.u.allFinite()) u_ = s.u;
  return u_;
}

}  // namespace pcvpc::controller
