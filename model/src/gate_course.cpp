#include "pcvpc/model/gate_course.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pcvpc::model {
namespace {

// Cubic Hermite basis and its first two derivatives in u.
void hermite(double u, double b[4], double db[4], double ddb[4]) {
  const double u2 = u * u, u3 = u2 * u;
  b[0] = 2 * u3 - 3 * u2 + 1;
  b[1] = u3 - 2 * u2 + u;
  b[2] = -2 * u3 + 3 * u2;
  b[3] = u3 - u2;
  db[0] = 6 * u2 - 6 * u;
  db[1] = 3 * u2 - 4 * u + 1;
  db[2] = -6 * u2 + 6 * u;
  db[3] = 3 * u2 - 2 * u;
  ddb[0] = 12 * u - 6;
  ddb[1] = 6 * u - 4;
  ddb[2] = -12 * u + 6;
  ddb[3] = 6 * u - 2;
}

double wrapPi(double a) { return std::atan2(std::sin(a), std::cos(a)); }

}  // namespace

GateCourseTrajectory::GateCourseTrajectory(const GateCourseSpec& spec) : spec_(spec) {
  const std::size_t n = spec.gate_centres_w.size();
  if (n == 0 || spec.gate_normals_w.size() != n) {
    throw std::invalid_argument("gate course: need one normal per gate and at least one gate");
  }
  knots_.push_back(spec.start_w);
  for (std::size_t i = 0; i < n; ++i) knots_.push_back(spec.gate_centres_w[i]);
  const Vec3 z_last = spec.gate_normals_w.back().normalized();
  knots_.push_back(spec.gate_centres_w.back() + std::max(spec.exit_m, 0.1) * z_last);
  for (std::size_t i = 0; i + 1 < knots_.size(); ++i) {
    if ((knots_[i + 1] - knots_[i]).norm() < 1e-3) {
      throw std::invalid_argument("gate course: coincident knots (start or gates)");
    }
  }
  tangents_.push_back((knots_[1] - knots_[0]).normalized());
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 z = spec.gate_normals_w[i];
    if (!(z.norm() > 1e-6)) throw std::invalid_argument("gate course: zero gate normal");
    tangents_.push_back(z.normalized());
  }
  tangents_.push_back(z_last);
  // Arc-length table: chords of each segment.
  cumulative_.push_back(0.0);
  knot_s_.push_back(0.0);
  for (std::size_t seg = 0; seg + 1 < knots_.size(); ++seg) {
    const double L = (knots_[seg + 1] - knots_[seg]).norm();
    Vec3 prev = knots_[seg];
    for (int j = 1; j <= kSamplesPerSegment; ++j) {
      const double u = static_cast<double>(j) / kSamplesPerSegment;
      double b[4], db[4], ddb[4];
      hermite(u, b, db, ddb);
      const Vec3 p = b[0] * knots_[seg] + b[1] * L * tangents_[seg] + b[2] * knots_[seg + 1] +
                     b[3] * L * tangents_[seg + 1];
      cumulative_.push_back(cumulative_.back() + (p - prev).norm());
      prev = p;
    }
    knot_s_.push_back(cumulative_.back());
  }
  const double length = cumulative_.back();
  if (spec.profile.kind == ProfileSpec::Kind::kThrustLimited) {
    ThrustLimits lim = spec.profile.limits;
    lim.v_max_mps = spec.v_max_mps;
    const auto path = [this](double s) {
      PathPoint pp;
      Vec3 p;
      geometryAt(s, &p, &pp.tangent, &pp.curvature);
      const double h = 1e-3;  // dψ/ds is discontinuous where the look-ahead point crosses a knot
      pp.heading_per_m = wrapPi(headingAt(s + h) - headingAt(s - h)) / (2.0 * h);
      return pp;
    };
    profile_ = std::make_shared<ThrustLimitedProfile>(length, path, lim);
  } else {
    profile_ = std::make_shared<TrapezoidalProfile>(length, spec.v_max_mps, spec.ramp_fraction);
  }
}

void GateCourseTrajectory::locate(double s, int* seg, double* u) const {
  s = std::clamp(s, 0.0, cumulative_.back());
  const auto it = std::upper_bound(cumulative_.begin() + 1, cumulative_.end() - 1, s);
  const auto j = static_cast<int>(it - cumulative_.begin());  // s in [cum[j-1], cum[j]]
  const double a = cumulative_[j - 1], b = cumulative_[j];
  const double frac = b > a ? (s - a) / (b - a) : 0.0;
  const int sample = j - 1;  // global index of the chord's start
  *seg = std::min(sample / kSamplesPerSegment, static_cast<int>(knots_.size()) - 2);
  const int local = sample - *seg * kSamplesPerSegment;
  *u = std::clamp((local + frac) / kSamplesPerSegment, 0.0, 1.0);
}

void GateCourseTrajectory::geometryAt(double s, Vec3* p, Vec3* tangent, Vec3* curvature) const {
  int seg = 0;
  double u = 0.0;
  locate(s, &seg, &u);
  const double L = (knots_[seg + 1] - knots_[seg]).norm();
  double b[4], db[4], ddb[4];
  hermite(u, b, db, ddb);
  const Vec3 c[4] = {knots_[seg], L * tangents_[seg], knots_[seg + 1], L * tangents_[seg + 1]};
  Vec3 p0 = Vec3::Zero(), d1 = Vec3::Zero(), d2 = Vec3::Zero();
  for (int i = 0; i < 4; ++i) {
    p0 += b[i] * c[i];
    d1 += db[i] * c[i];
    d2 += ddb[i] * c[i];
  }
  *p = p0;
  const double speed = std::max(d1.norm(), 1e-9);
  const Vec3 T = d1 / speed;
  *tangent = T;
  // κ = dT/ds = (p'' − (p''·T) T) / |p'|².
  *curvature = (d2 - d2.dot(T) * T) / (speed * speed);
}

double GateCourseTrajectory::headingAt(double s) const {
  Vec3 p, T, k;
  geometryAt(std::clamp(s + spec_.heading_lookahead_m, 0.0, length()), &p, &T, &k);
  if (std::hypot(T.x(), T.y()) < 1e-6) geometryAt(s, &p, &T, &k);  // vertical: own tangent
  return std::atan2(T.y(), T.x());
}

double GateCourseTrajectory::gateTime(std::size_t i) const {
  const double s_gate = gateArcLength(i);
  double lo = 0.0, hi = duration();
  for (int it = 0; it < 60; ++it) {  // s(t) is non-decreasing
    const double mid = 0.5 * (lo + hi);
    double s = 0, v = 0, a = 0;
    profile_->at(mid, &s, &v, &a);
    (s < s_gate ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

TrajectorySample GateCourseTrajectory::sample(double t) const {
  double s = 0, v = 0, a = 0;
  profile_->at(t, &s, &v, &a);
  Vec3 p, T, k;
  geometryAt(s, &p, &T, &k);
  TrajectorySample out;
  out.p_w = p;
  out.v_w = v * T;
  out.a_w = a * T + v * v * k;
  out.yaw = headingAt(s);
  const double h = 1e-3;  // dψ/ds is discontinuous where the look-ahead point crosses a knot
  out.yaw_rate = v * wrapPi(headingAt(s + h) - headingAt(s - h)) / (2.0 * h);
  return out;
}

}  // namespace pcvpc::model
