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

namespace {

// Specific thrust, without the tangential acceleration, of a point mass at speed v on `pp`:
// b = v² κ + g e_z + k_d v T.
Vec3 thrustWithoutTangential(const PathPoint& pp, double v, const ThrustLimits& l) {
  return v * v * pp.curvature + Vec3(0.0, 0.0, l.gravity_m_s2) + l.drag_per_s * v * pp.tangent;
}

// Whether the landmark (if the path gives one) lies within the elevation bound of a body whose
// thrust axis is along f: d·f ≤ sin(elevation_max) |f|.
bool landmarkInView(const PathPoint& pp, const Vec3& f, const ThrustLimits& l) {
  if (l.landmark_elevation_max_rad >= 0.5 * M_PI || pp.to_landmark.isZero()) return true;
  return pp.to_landmark.dot(f) <= std::sin(l.landmark_elevation_max_rad) * f.norm();
}

// The feasible tangential accelerations at speed v: |a_t T + b| ≤ c is a_t² + 2 a_t T·b + |b|² − c²
// ≤ 0, then the landmark's elevation bound, which a_t = 0 meets below the speed limit: each end
// of the thrust interval that breaks it is moved towards 0 by bisection (the elevation is
// monotonic in a_t on each side of 0 for the paths flown here). False when no a_t is feasible
// (the speed itself is infeasible there).
bool tangentialRange(const PathPoint& pp, double v, const ThrustLimits& l, double* a_min,
                     double* a_max) {
  const Vec3 b = thrustWithoutTangential(pp, v, l);
  const double c = l.thrust_max_m_s2 - l.margin_m_s2;
  const double tb = pp.tangent.dot(b);
  const double disc = tb * tb - b.squaredNorm() + c * c;
  if (disc < 0.0) return false;
  *a_min = -tb - std::sqrt(disc);
  *a_max = -tb + std::sqrt(disc);
  const auto in_view = [&](double a) { return landmarkInView(pp, a * pp.tangent + b, l); };
  const double a0 = std::clamp(0.0, *a_min, *a_max);
  if (!in_view(a0)) return false;
  for (double* end : {a_min, a_max}) {
    if (in_view(*end)) continue;
    double ok = a0, bad = *end;
    for (int it = 0; it < 40; ++it) {
      const double mid = 0.5 * (ok + bad);
      (in_view(mid) ? ok : bad) = mid;
    }
    *end = ok;
  }
  return true;
}

// The largest speed, at a_t = 0, that keeps thrust, heading rate and the landmark's elevation
// within the limits at `pp` (at rest the landmark must be in view: the caller's bound).
double speedLimit(const PathPoint& pp, const ThrustLimits& l) {
  double hi = l.v_max_mps;
  if (std::abs(pp.heading_per_m) > 1e-12) {
    hi = std::min(hi, l.yaw_rate_max_rad_s / std::abs(pp.heading_per_m));
  }
  const double c = l.thrust_max_m_s2 - l.margin_m_s2;
  const auto feasible = [&](double v) {
    const Vec3 f = thrustWithoutTangential(pp, v, l);
    return f.norm() <= c && landmarkInView(pp, f, l);
  };
  if (feasible(hi)) return hi;
  double lo = 0.0;  // feasible: c > g is checked by the caller
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    (feasible(mid) ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace

ThrustLimitedProfile::ThrustLimitedProfile(double length_m,
                                           const std::function<PathPoint(double s)>& path,
                                           const ThrustLimits& limits, int segments) {
  if (!(length_m > 0.0) || segments < 2 || !(limits.v_max_mps > 0.0)) {
    throw std::invalid_argument("ThrustLimitedProfile: need length > 0, v_max > 0, segments >= 2");
  }
  if (!(limits.thrust_max_m_s2 - limits.margin_m_s2 > limits.gravity_m_s2)) {
    throw std::invalid_argument(
        "ThrustLimitedProfile: c_max − margin must exceed gravity (nothing else can be flown)");
  }
  const auto n = static_cast<std::size_t>(segments);
  const double ds = length_m / segments;
  std::vector<PathPoint> pts(n + 1);
  std::vector<double> vlim(n + 1);
  s_.resize(n + 1);
  for (std::size_t i = 0; i <= n; ++i) {
    s_[i] = ds * static_cast<double>(i);
    pts[i] = path(s_[i]);
    // A floor keeps the time integral finite at corners (unbounded curvature: a near stop).
    vlim[i] = std::max(speedLimit(pts[i], limits), 1e-3);
  }
  vlim.front() = vlim.back() = 0.0;  // from rest, to rest

  // Forward pass: the largest feasible acceleration, evaluated at both ends of the step (the
  // smaller is used, so the constant acceleration of the step is feasible at its end as well).
  const auto step_speed = [&](std::size_t i, double v, bool forward) {
    double a_min = 0.0, a_max = 0.0;
    if (!tangentialRange(pts[i], v, limits, &a_min, &a_max)) return v;
    double a = forward ? a_max : -a_min;
    const double v1 = std::sqrt(std::max(0.0, v * v + 2.0 * a * ds));
    const std::size_t j = forward ? i + 1 : i - 1;
    if (tangentialRange(pts[j], v1, limits, &a_min, &a_max)) {
      a = std::min(a, forward ? a_max : -a_min);
    }
    return std::sqrt(std::max(0.0, v * v + 2.0 * std::max(a, 0.0) * ds));
  };
  v_.assign(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) v_[i + 1] = std::min(vlim[i + 1], step_speed(i, v_[i], true));
  // Backward pass: the largest feasible deceleration (drag helps).
  for (std::size_t i = n; i > 0; --i) {
    v_[i - 1] = std::min(v_[i - 1], step_speed(i, v_[i], false));
  }
  t_.assign(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) t_[i + 1] = t_[i] + 2.0 * ds / (v_[i] + v_[i + 1]);
}

void ThrustLimitedProfile::at(double t, double* s, double* v, double* a) const {
  t = std::clamp(t, 0.0, t_.back());
  auto it = std::upper_bound(t_.begin(), t_.end(), t);
  std::size_t i = it == t_.begin() ? 0 : static_cast<std::size_t>(it - t_.begin()) - 1;
  if (i + 1 >= t_.size()) i = t_.size() - 2;
  const double ds = s_[i + 1] - s_[i];
  const double acc = (v_[i + 1] * v_[i + 1] - v_[i] * v_[i]) / (2.0 * ds);
  const double tau = t - t_[i];
  *v = std::max(0.0, v_[i] + acc * tau);
  *s = std::min(s_[i] + v_[i] * tau + 0.5 * acc * tau * tau, s_.back());
  *a = t >= t_.back() ? 0.0 : acc;
}

double ThrustLimitedProfile::peakSpeed() const { return *std::max_element(v_.begin(), v_.end()); }

namespace {

std::shared_ptr<const SpeedProfile> makeProfile(double length_m, double v_max_mps,
                                                double ramp_fraction, const ProfileSpec& spec,
                                                const std::function<PathPoint(double)>& path) {
  if (spec.kind == ProfileSpec::Kind::kTrapezoid) {
    return std::make_shared<TrapezoidalProfile>(length_m, v_max_mps, ramp_fraction);
  }
  ThrustLimits limits = spec.limits;
  limits.v_max_mps = v_max_mps;
  return std::make_shared<ThrustLimitedProfile>(length_m, path, limits);
}

// Unit direction from p to the landmark at `target` (zero when p is on it).
Vec3 landmarkDirection(const Vec3& target, const Vec3& p) {
  const Vec3 d = target - p;
  return d.norm() > 1e-9 ? Vec3(d.normalized()) : Vec3(Vec3::Zero());
}

// Rate of a heading that faces `target` from p moving at velocity v: d/dt atan2(dy, dx) with
// ḋ = −v. With the unit tangent for v it is dψ/ds.
double headingRate(YawMode mode, const Vec3& target, const Vec3& p, const Vec3& v) {
  if (mode == YawMode::kFixed) return 0.0;
  const Vec3 d = target - p;
  const double r2 = d.x() * d.x() + d.y() * d.y();
  return r2 > 1e-12 ? (d.x() * -v.y() - d.y() * -v.x()) / r2 : 0.0;
}

}  // namespace

TrajectoryDemand demandOf(const Trajectory& trajectory, double drag_per_s, double gravity_m_s2,
                          double dt_s) {
  TrajectoryDemand d;
  const double T = trajectory.duration();
  const int n = std::max(1, static_cast<int>(std::ceil(T / dt_s)));
  const auto thrustOf = [&](const TrajectorySample& s) {
    return (s.a_w + Vec3(0.0, 0.0, gravity_m_s2) + drag_per_s * s.v_w).norm();
  };
  const auto thrust = [&](double t) { return thrustOf(trajectory.sample(t)); };
  for (int k = 0; k <= n; ++k) {
    const double t = T * k / n;
    const TrajectorySample s = trajectory.sample(t);
    const double f = thrustOf(s);
    if (f > d.max_thrust_m_s2) {
      d.max_thrust_m_s2 = f;
      d.at_time_s = t;
    }
    d.max_yaw_rate_rad_s = std::max(d.max_yaw_rate_rad_s, std::abs(s.yaw_rate));
  }
  // The peak often sits on a kink of the profile (the end of a ramp): refine it within the grid
  // interval on either side by a ternary search (the demand is unimodal there).
  double lo = std::max(0.0, d.at_time_s - T / n), hi = std::min(T, d.at_time_s + T / n);
  for (int it = 0; it < 60; ++it) {
    const double m1 = lo + (hi - lo) / 3.0, m2 = hi - (hi - lo) / 3.0;
    if (thrust(m1) < thrust(m2)) {
      lo = m1;
    } else {
      hi = m2;
    }
  }
  const double t_peak = 0.5 * (lo + hi);
  if (thrust(t_peak) > d.max_thrust_m_s2) {
    d.max_thrust_m_s2 = thrust(t_peak);
    d.at_time_s = t_peak;
  }
  return d;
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
  s->yaw_rate = headingRate(mode, target, s->p_w, s->v_w);
}
}  // namespace

ArcTrajectory::ArcTrajectory(const ArcSpec& spec) : spec_(spec) {
  if (spec.passes < 1) throw std::invalid_argument("ArcTrajectory: passes must be >= 1");
  const double span = spec.phi_end_rad - spec.phi_start_rad;
  const double L = spec.radius_m * std::abs(span);
  const double sgn = span >= 0 ? 1.0 : -1.0;
  // Geometry at distance s from the start. Passes alternate direction; the heading rate bound
  // takes the larger of the two directions at each distance (equal for a centred heading target),
  // so one profile serves every pass. The tangent and curvature are the same either way.
  const auto point = [&](double s) {
    const double phi = spec.phi_start_rad + sgn * s / spec.radius_m;
    const Vec3 er(std::cos(phi), std::sin(phi), 0.0);
    const Vec3 et = sgn * Vec3(-std::sin(phi), std::cos(phi), 0.0);
    return std::make_pair(Vec3(spec.centre_w + spec.radius_m * er),
                          PathPoint{et, -er / spec.radius_m, 0.0});
  };
  const auto path = [&](double s) {
    auto [p, pp] = point(s);
    auto [q, qq] = point(L - s);
    pp.heading_per_m =
        std::max(std::abs(headingRate(spec.yaw_mode, spec.yaw_target_w, p, pp.tangent)),
                 std::abs(headingRate(spec.yaw_mode, spec.yaw_target_w, q, qq.tangent)));
    if (spec.yaw_mode == YawMode::kTowardsPoint) {
      // The landmark as faced on the first pass. On an arc centred on the landmark the return
      // passes are its mirror image (the same d·κ and d_z at the same distance); on another arc
      // the elevation bound holds for the first pass only.
      pp.to_landmark = landmarkDirection(spec.yaw_target_w, p);
    }
    return pp;
  };
  profile_ = makeProfile(L, spec.v_max_mps, spec.ramp_fraction, spec.profile, path);
}

double ArcTrajectory::duration() const { return profile_->duration() * spec_.passes; }

TrajectorySample ArcTrajectory::sample(double t) const {
  t = std::clamp(t, 0.0, duration());
  const double tp = profile_->duration();
  int pass = std::min(static_cast<int>(t / tp), spec_.passes - 1);
  const double tl = t - pass * tp;
  double s = 0, v = 0, a = 0;
  profile_->at(tl, &s, &v, &a);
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

WaypointTrajectory::WaypointTrajectory(const WaypointSpec& spec) : spec_(spec) {
  if (spec.points_w.size() < 2) throw std::invalid_argument("WaypointTrajectory: need >= 2 points");
  cumulative_.push_back(0.0);
  for (std::size_t i = 1; i < spec_.points_w.size(); ++i) {
    cumulative_.push_back(cumulative_.back() + (spec_.points_w[i] - spec_.points_w[i - 1]).norm());
  }
  const double L = cumulative_.back();
  // Geometry by central differences of the polyline (a corner shows as a curvature of order
  // angle / h: the profile all but stops there).
  const double h = std::max(1e-6, 1e-4 * L);
  const auto path = [&](double s) {
    const double sc = std::clamp(s, h, L - h);
    const Vec3 p0 = positionAt(sc - h), p1 = positionAt(sc), p2 = positionAt(sc + h);
    PathPoint pp;
    pp.tangent = (p2 - p0).normalized();
    pp.curvature = (p2 - 2.0 * p1 + p0) / (h * h);
    pp.heading_per_m = headingRate(spec_.yaw_mode, spec_.yaw_target_w, p1, pp.tangent);
    if (spec_.yaw_mode == YawMode::kTowardsPoint) {
      pp.to_landmark = landmarkDirection(spec_.yaw_target_w, p1);
    }
    return pp;
  };
  profile_ = makeProfile(L, spec.v_max_mps, spec.ramp_fraction, spec.profile, path);
}

Vec3 WaypointTrajectory::positionAt(double s) const {
  std::size_t seg = 1;
  while (seg + 1 < cumulative_.size() && s > cumulative_[seg]) ++seg;
  const Vec3& p0 = spec_.points_w[seg - 1];
  const Vec3& p1 = spec_.points_w[seg];
  const double seg_len = cumulative_[seg] - cumulative_[seg - 1];
  return seg_len > 0 ? Vec3(p0 + (p1 - p0) * ((s - cumulative_[seg - 1]) / seg_len)) : p0;
}

TrajectorySample WaypointTrajectory::sample(double t) const {
  double s = 0, v = 0, a = 0;
  profile_->at(t, &s, &v, &a);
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
