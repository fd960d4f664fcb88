#include "pcvpc/model/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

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

// The minimum-time profile on the grid s_i = i ds through `pts`: speeds v and times t.
void minimumTimeOnGrid(const std::vector<PathPoint>& pts, double ds, const ThrustLimits& limits,
                       std::vector<double>* v_out, std::vector<double>* t_out) {
  const std::size_t n = pts.size() - 1;
  std::vector<double> vlim(n + 1);
  for (std::size_t i = 0; i <= n; ++i) {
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
  std::vector<double>& v = *v_out;
  v.assign(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) v[i + 1] = std::min(vlim[i + 1], step_speed(i, v[i], true));
  // Backward pass: the largest feasible deceleration (drag helps).
  for (std::size_t i = n; i > 0; --i) v[i - 1] = std::min(v[i - 1], step_speed(i, v[i], false));
  std::vector<double>& t = *t_out;
  t.assign(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) t[i + 1] = t[i] + 2.0 * ds / (v[i] + v[i + 1]);
}

// s, v and a at time t of a profile with constant acceleration between grid points (clamped).
void gridAt(const std::vector<double>& s_grid, const std::vector<double>& v_grid,
            const std::vector<double>& t_grid, double t, double* s, double* v, double* a) {
  t = std::clamp(t, 0.0, t_grid.back());
  auto it = std::upper_bound(t_grid.begin(), t_grid.end(), t);
  std::size_t i = it == t_grid.begin() ? 0 : static_cast<std::size_t>(it - t_grid.begin()) - 1;
  if (i + 1 >= t_grid.size()) i = t_grid.size() - 2;
  const double ds = s_grid[i + 1] - s_grid[i];
  const double acc = (v_grid[i + 1] * v_grid[i + 1] - v_grid[i] * v_grid[i]) / (2.0 * ds);
  const double tau = t - t_grid[i];
  *v = std::max(0.0, v_grid[i] + acc * tau);
  *s = std::min(s_grid[i] + v_grid[i] * tau + 0.5 * acc * tau * tau, s_grid.back());
  *a = t >= t_grid.back() ? 0.0 : acc;
}

// Specific thrust of the profile sample (s, v, a) on `path`.
Vec3 thrustOnPath(const PathPoint& pp, double v, double a, const ThrustLimits& l) {
  return a * pp.tangent + thrustWithoutTangential(pp, v, l);
}

// The minimum-time grid profile averaged over a window of w seconds, sampled every dt from rest
// to rest (see ThrustLimitedProfile): the window means of s*, v* and their derivatives, exact for
// the grid profile's piecewise-constant acceleration (S* = ∫ s* dt is a cubic per grid step).
void windowAverage(const std::vector<double>& s_grid, const std::vector<double>& v_grid,
                   const std::vector<double>& t_grid, double w, double dt, std::vector<double>* s,
                   std::vector<double>* v, std::vector<double>* a) {
  const std::size_t n = s_grid.size() - 1;
  const double T = t_grid.back(), L = s_grid.back();
  std::vector<double> S(n + 1, 0.0);  // ∫_0^{t_i} s* dt
  for (std::size_t i = 0; i < n; ++i) {
    const double h = t_grid[i + 1] - t_grid[i];
    const double acc = (v_grid[i + 1] - v_grid[i]) / h;
    S[i + 1] = S[i] + s_grid[i] * h + 0.5 * v_grid[i] * h * h + acc * h * h * h / 6.0;
  }
  const auto state = [&](double t, double* s_t, double* v_t, double* S_t) {
    if (t <= 0.0) {
      *s_t = *v_t = *S_t = 0.0;
      return;
    }
    if (t >= T) {
      *s_t = L;
      *v_t = 0.0;
      *S_t = S[n] + L * (t - T);
      return;
    }
    const auto it = std::upper_bound(t_grid.begin(), t_grid.end(), t);
    const std::size_t i = static_cast<std::size_t>(it - t_grid.begin()) - 1;  // 0 < t < T
    const double acc = (v_grid[i + 1] - v_grid[i]) / (t_grid[i + 1] - t_grid[i]);
    const double tau = t - t_grid[i];
    *v_t = v_grid[i] + acc * tau;
    *s_t = s_grid[i] + v_grid[i] * tau + 0.5 * acc * tau * tau;
    *S_t = S[i] + s_grid[i] * tau + 0.5 * v_grid[i] * tau * tau + acc * tau * tau * tau / 6.0;
  };
  const auto k_end = static_cast<std::size_t>(std::ceil((T + w) / dt));
  s->assign(k_end + 1, 0.0);
  v->assign(k_end + 1, 0.0);
  a->assign(k_end + 1, 0.0);
  for (std::size_t k = 0; k <= k_end; ++k) {
    const double t = dt * static_cast<double>(k);
    double s1, v1, S1, s0, v0, S0;
    state(t, &s1, &v1, &S1);
    state(t - w, &s0, &v0, &S0);
    (*s)[k] = std::clamp((S1 - S0) / w, 0.0, L);
    (*v)[k] = std::max(0.0, (s1 - s0) / w);
    (*a)[k] = (v1 - v0) / w;
  }
}

// How far a sampled profile (every dt) is from the limits: the largest tilt rate of f / |f|
// between samples, with f from the velocity vectors' central differences (so that a kink of the
// path, where the tangent turns at once, shows as the instant tilt it is), and whether thrust,
// heading rate and the landmark's elevation hold at every sample (to a relative 1e-3: the
// minimum-time grid profile's own interpolation error).
struct SampledDemand {
  double tilt_rate = 0.0;
  double tilt_rate_at_s = 0.0;
  bool within_other_limits = true;
};
SampledDemand sampledDemand(const std::vector<double>& s, const std::vector<double>& v,
                            const std::vector<double>& a, double dt,
                            const std::function<PathPoint(double)>& path, const ThrustLimits& l) {
  SampledDemand d;
  const double c = (l.thrust_max_m_s2 - l.margin_m_s2) * (1.0 + 1e-3);
  ThrustLimits loose = l;
  loose.landmark_elevation_max_rad = std::min(0.5 * M_PI, l.landmark_elevation_max_rad + 1e-3);
  std::vector<PathPoint> pp(s.size());
  for (std::size_t k = 0; k < s.size(); ++k) pp[k] = path(s[k]);
  const auto velocity = [&](std::size_t k) -> Vec3 { return v[k] * pp[k].tangent; };
  Vec3 z_prev = Vec3::UnitZ();
  for (std::size_t k = 0; k < s.size(); ++k) {
    const Vec3 f = thrustOnPath(pp[k], v[k], a[k], l);
    if (f.norm() > c ||
        v[k] * std::abs(pp[k].heading_per_m) > l.yaw_rate_max_rad_s * (1.0 + 1e-3) ||
        !landmarkInView(pp[k], f, loose)) {
      d.within_other_limits = false;
    }
    if (k == 0 || k + 1 == s.size()) continue;
    const Vec3 f_fd = (velocity(k + 1) - velocity(k - 1)) / (2.0 * dt) +
                      Vec3(0.0, 0.0, l.gravity_m_s2) + l.drag_per_s * velocity(k);
    const Vec3 z = f_fd.normalized();
    if (k > 1) {
      const double rate = std::atan2(z_prev.cross(z).norm(), z_prev.dot(z)) / dt;
      if (rate > d.tilt_rate) {
        d.tilt_rate = rate;
        d.tilt_rate_at_s = s[k];
      }
    }
    z_prev = z;
  }
  return d;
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
  if (!(limits.tilt_rate_max_rad_s >= 0.0)) {
    throw std::invalid_argument("ThrustLimitedProfile: tilt_rate_max_rad_s must be >= 0");
  }
  const auto n = static_cast<std::size_t>(segments);
  const double ds = length_m / segments;
  std::vector<PathPoint> pts(n + 1);
  s_.resize(n + 1);
  for (std::size_t i = 0; i <= n; ++i) {
    s_[i] = ds * static_cast<double>(i);
    pts[i] = path(s_[i]);
  }
  minimumTimeOnGrid(pts, ds, limits, &v_, &t_);
  const double omega = limits.tilt_rate_max_rad_s;
  if (omega == 0.0) return;

  // The first window spreads the largest step of a* over the tilt ω allows at the smallest |f|.
  double a_lo = 0.0, a_hi = 0.0, f_min = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const double acc = (v_[i + 1] * v_[i + 1] - v_[i] * v_[i]) / (2.0 * ds);
    a_lo = std::min(a_lo, acc);
    a_hi = std::max(a_hi, acc);
    f_min = std::min(f_min, thrustOnPath(pts[i], v_[i], acc, limits).norm());
  }
  double w = std::max(10.0 * kAveragedStep, (a_hi - a_lo) / (omega * f_min));
  ThrustLimits tight = limits;
  SampledDemand d;
  const auto meets = [&](double window) {
    windowAverage(s_, v_, t_, window, kAveragedStep, &avg_s_, &avg_v_, &avg_a_);
    d = sampledDemand(avg_s_, avg_v_, avg_a_, kAveragedStep, path, limits);
    return d.tilt_rate <= omega * (1.0 + 1e-3) && d.within_other_limits;
  };
  constexpr int kIterations = 60, kTightenings = 10;
  int tightenings = 0;
  for (int it = 0; it < kIterations; ++it) {
    if (meets(w)) {
      // The first window that meets the bound spreads the largest step over the smallest |f|;
      // the smallest that does (bisection) is the fastest averaged profile.
      double lo = 0.0;
      for (int b = 0; b < 12; ++b) {
        const double mid = 0.5 * (lo + w);
        (meets(mid) ? w : lo) = mid;
      }
      meets(w);
      window_s_ = w;
      return;
    }
    // A wider window lowers the tilt rate of a*'s steps (∝ 1/W); what it leaves comes from the
    // path and the speed, which tightening lowers.
    const bool tilt_ok = d.tilt_rate <= omega * (1.0 + 1e-3);
    if (!tilt_ok) w *= std::min(2.0, d.tilt_rate / omega) * 1.01;
    if (w > t_.back()) break;  // a window longer than the profile: not its steps, the path
    if (!d.within_other_limits || (!tilt_ok && it >= kIterations / 2)) {
      // A few tightenings absorb what averaging adds near the thrust bound; more mean the path
      // itself asks for the tilt.
      if (++tightenings > kTightenings) break;
      tight.margin_m_s2 += 0.02 * (tight.thrust_max_m_s2 - tight.margin_m_s2 - tight.gravity_m_s2);
      tight.yaw_rate_max_rad_s *= 0.98;
      tight.v_max_mps *= 0.98;
      if (tight.landmark_elevation_max_rad < 0.5 * M_PI) tight.landmark_elevation_max_rad *= 0.98;
      minimumTimeOnGrid(pts, ds, tight, &v_, &t_);
    }
  }
  avg_s_.clear();
  avg_v_.clear();
  avg_a_.clear();
  throw std::invalid_argument(
      "ThrustLimitedProfile: no averaging window meets the tilt-rate bound of " +
      std::to_string(omega) + " rad/s (the profile still asks for " + std::to_string(d.tilt_rate) +
      " rad/s at s = " + std::to_string(d.tilt_rate_at_s) +
      " m): the path's curvature must be continuous");
}

double ThrustLimitedProfile::duration() const {
  return avg_s_.empty() ? t_.back() : kAveragedStep * static_cast<double>(avg_s_.size() - 1);
}

void ThrustLimitedProfile::at(double t, double* s, double* v, double* a) const {
  if (avg_s_.empty()) {
    gridAt(s_, v_, t_, t, s, v, a);
    return;
  }
  // Linear acceleration between samples, its integrals from the sample before t.
  const double dt = kAveragedStep;
  t = std::clamp(t, 0.0, duration());
  const auto k = std::min(static_cast<std::size_t>(t / dt), avg_s_.size() - 2);
  const double tau = t - dt * static_cast<double>(k);
  const double jerk = (avg_a_[k + 1] - avg_a_[k]) / dt;
  *a = avg_a_[k] + jerk * tau;
  *v = std::max(0.0, avg_v_[k] + avg_a_[k] * tau + 0.5 * jerk * tau * tau);
  *s = std::min(
      avg_s_[k] + avg_v_[k] * tau + 0.5 * avg_a_[k] * tau * tau + jerk * tau * tau * tau / 6.0,
      s_.back());
}

double ThrustLimitedProfile::peakSpeed() const {
  const std::vector<double>& v = avg_v_.empty() ? v_ : avg_v_;
  return *std::max_element(v.begin(), v.end());
}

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
  if (spec.profile.kind == ProfileSpec::Kind::kThrustLimited &&
      spec.profile.limits.tilt_rate_max_rad_s > 0.0) {
    for (std::size_t i = 1; i + 1 < spec_.points_w.size(); ++i) {
      const Vec3 in = spec_.points_w[i] - spec_.points_w[i - 1];
      const Vec3 out = spec_.points_w[i + 1] - spec_.points_w[i];
      if (in.cross(out).norm() > 1e-9 * in.norm() * out.norm()) {
        throw std::invalid_argument(
            "WaypointTrajectory: a tilt-rate bound needs a path with continuous curvature; the "
            "corner at waypoint " +
            std::to_string(i) + " turns the thrust axis at once");
      }
    }
  }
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

double TimeScale::rampEnd() const {
  if (rate0 >= 1.0) return 0.0;
  if (rate_dot <= 0.0) return std::numeric_limits<double>::infinity();
  return (1.0 - rate0) / rate_dot;
}

double TimeScale::pathTime(double tau) const {
  if (rate0 >= 1.0) return s0 + tau;
  if (tau <= 0.0) return s0 + rate0 * tau;
  const double t1 = rampEnd();
  if (tau <= t1) return s0 + rate0 * tau + 0.5 * rate_dot * tau * tau;
  // The ramp's end, then rate 1.
  return s0 + rate0 * t1 + 0.5 * rate_dot * t1 * t1 + (tau - t1);
}

double TimeScale::rate(double tau) const {
  if (rate0 >= 1.0) return 1.0;
  if (tau <= 0.0) return rate0;
  return tau < rampEnd() ? rate0 + rate_dot * tau : 1.0;
}

double TimeScale::rateDot(double tau) const {
  return tau >= 0.0 && tau < rampEnd() ? rate_dot : 0.0;
}

TimeScale TimeScale::from(double tau) const {
  const double r = rate(tau);
  return {pathTime(tau), r, r < 1.0 ? rate_dot : 0.0};
}

TrajectorySample sampleScaled(const Trajectory& trajectory, const TimeScale& scale, double tau) {
  if (scale.identity()) return trajectory.sample(scale.s0 + tau);
  const double s = scale.pathTime(tau);
  const double r = scale.rate(tau);
  const double r_dot = scale.rateDot(tau);
  TrajectorySample out = trajectory.sample(s);
  out.a_w = out.a_w * (r * r) + out.v_w * r_dot;
  out.v_w *= r;
  out.yaw_rate *= r;
  return out;
}

}  // namespace pcvpc::model
