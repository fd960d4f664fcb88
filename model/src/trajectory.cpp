#include "pcvpc/model/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pcvpc::model {

TrapezoidalProfile::TrapezoidalProfile(double length_m, double v_max_mps, double ramp_fraction)
    : length_(length_m), v_max_(v_max_mps) {
  if (!(length_m > 0) || !(v_max_mps > 0) || !(ramp_fraction > 0 && ramp_fraction <= 0.5)) {
    throw std::invalid_argument(
        "TrapezoidalProfile: need length > 0, v_max > 0, ramp_fraction in (0, 0.5]");
  }
  const double s_ramp = ramp_fraction * length_m;
  accel_ = v_max_ * v_max_ / (2.0 * s_ramp);
  t_ramp_ = v_max_ / accel_;
  t_cruise_ = (length_m - 2.0 * s_ramp) / v_max_;
  duration_ = 2.0 * t_ramp_ + t_cruise_;
}

void TrapezoidalProfile::at(double t, double* s, double* v, double* a) const {
  t = std::clamp(t, 0.0, duration_);
  if (t < t_ramp_) {
    *s = 0.5 * accel_ * t * t;
    *v = accel_ * t;
    *a = accel_;
  } else if (t < t_ramp_ + t_cruise_) {
    *s = 0.5 * accel_ * t_ramp_ * t_ramp_ + v_max_ * (t - t_ramp_);
    *v = v_max_;
    *a = 0.0;
  } else {
    const double tr = duration_ - t;  // time to the end
    *s = length_ - 0.5 * accel_ * tr * tr;
    *v = accel_ * tr;
    *a = t >= duration_ ? 0.0 : -accel_;
  }
}

double yawTowards(const Vec3& p_w, const Vec3& target_w) {
  const Vec3 d = target_w - p_w;
  return std::atan2(d.y(), d.x());
}

namespace {
// Heading, heading rate for a sample with position p and velocity v.
void fillYaw(YawMode mode, const Vec3& target, double fixed, TrajectorySample* s) {
  if (mode == YawMode::kFixed) {
    s->yaw = fixed;
    s->yaw_rate = 0.0;
    return;
  }
  const Vec3 d = target - s->p_w;
  s->yaw = std::atan2(d.y(), d.x());
  const double r2 = d.x() * d.x() + d.y() * d.y();
  // d/dt atan2(dy, dx) with ḋ = -v.
  s->yaw_rate = r2 > 1e-12 ? (d.x() * -s->v_w.y() - d.y() * -s->v_w.x()) / r2 : 0.0;
}
}  // namespace

ArcTrajectory::ArcTrajectory(const ArcSpec& spec)
    : spec_(spec),
      profile_(spec.radius_m * std::abs(spec.phi_end_rad - spec.phi_start_rad), spec.v_max_mps,
               spec.ramp_fraction) {
  if (spec.passes < 1) throw std::invalid_argument("ArcTrajectory: passes must be >= 1");
}

double ArcTrajectory::duration() const { return profile_.duration() * spec_.passes; }

TrajectorySample ArcTrajectory::sample(double t) const {
  t = std::clamp(t, 0.0, duration());
  const double tp = profile_.duration();
  int pass = std::min(static_cast<int>(t / tp), spec_.passes - 1);
  const double tl = t - pass * tp;
  double s = 0, v = 0, a = 0;
  profile_.at(tl, &s, &v, &a);
  // Direction of travel in angle: +1 from start to end on odd passes.
  const double span = spec_.phi_end_rad - spec_.phi_start_rad;
  const double sgn_span = span >= 0 ? 1.0 : -1.0;
  const bool forward = pass % 2 == 0;
  const double r = spec_.radius_m;
  const double dir = (forward ? 1.0 : -1.0) * sgn_span;  // dφ/ds sign
  const double phi =
      forward ? spec_.phi_start_rad + sgn_span * s / r : spec_.phi_end_rad - sgn_span * s / r;
  const double phid = dir * v / r;
  const double phidd = dir * a / r;
  const Vec3 er(std::cos(phi), std::sin(phi), 0.0);
  const Vec3 et(-std::sin(phi), std::cos(phi), 0.0);
  TrajectorySample out;
  out.p_w = spec_.centre_w + r * er;
  out.v_w = r * phid * et;
  out.a_w = r * phidd * et - r * phid * phid * er;
  fillYaw(spec_.yaw_mode, spec_.yaw_target_w, spec_.fixed_yaw_rad, &out);
  return out;
}

WaypointTrajectory::WaypointTrajectory(const WaypointSpec& spec)
    : spec_(spec),
      cumulative_(),
      profile_(
          [&] {
            if (spec.points_w.size() < 2)
              throw std::invalid_argument("WaypointTrajectory: need >= 2 points");
            double L = 0;
            for (std::size_t i = 1; i < spec.points_w.size(); ++i) {
              L += (spec.points_w[i] - spec.points_w[i - 1]).norm();
            }
            return L;
          }(),
          spec.v_max_mps, spec.ramp_fraction) {
  cumulative_.push_back(0.0);
  for (std::size_t i = 1; i < spec_.points_w.size(); ++i) {
    cumulative_.push_back(cumulative_.back() + (spec_.points_w[i] - spec_.points_w[i - 1]).norm());
  }
}

TrajectorySample WaypointTrajectory::sample(double t) const {
  double s = 0, v = 0, a = 0;
  profile_.at(t, &s, &v, &a);
  std::size_t seg = 1;
  while (seg + 1 < cumulative_.size() && s > cumulative_[seg]) ++seg;
  const Vec3& p0 = spec_.points_w[seg - 1];
  const Vec3& p1 = spec_.points_w[seg];
  const double seg_len = cumulative_[seg] - cumulative_[seg - 1];
  const Vec3 dir = seg_len > 0 ? Vec3((p1 - p0) / seg_len) : Vec3::Zero();
  TrajectorySample out;
  out.p_w = p0 + dir * (s - cumulative_[seg - 1]);
  out.v_w = dir * v;
  out.a_w = dir * a;
  fillYaw(spec_.yaw_mode, spec_.yaw_target_w, spec_.fixed_yaw_rad, &out);
  return out;
}

}  // namespace pcvpc::model
