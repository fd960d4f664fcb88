#pragma once
/// @file
/// Drives a VelocityAttitudeFeatureEstimator with SyntheticFlight events and scores its estimate
/// against the generator's truth at every IMU sample. The generator writes the messages a node
/// would receive; feed() hands them to the library through the node's conversions.

#include <cmath>
#include <functional>
#include <vector>

#include "pcvpc/estimator/estimator.hpp"
#include "pcvpc/estimator/estimator_messages.hpp"
#include "pcvpc/model/bearing.hpp"
#include "synthetic_flight.hpp"

namespace pcvpc::estimator::testing {

inline void feed(VelocityAttitudeFeatureEstimator& est, const Event& e) {
  switch (e.kind) {
    case Event::Kind::kImu:
      est.onImu(fromMessage(e.imu));
      break;
    case Event::Kind::kVelocity:
      est.onVelocity(fromMessage(e.velocity));
      break;
    case Event::Kind::kHeading:
      est.onHeading(fromMessage(e.heading));
      break;
    case Event::Kind::kTag:
      est.onTag(fromMessage(e.tag));
      break;
  }
}

inline double wrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }
inline double deg(double rad) { return rad * 180.0 / M_PI; }

/// Errors of one estimate against the truth at its utime.
struct Errors {
  double t = 0.0;
  Vec3 v_err = Vec3::Zero();            ///< estimate − truth [m/s]
  double roll = 0, pitch = 0, yaw = 0;  ///< estimate − truth [rad]
  bool feature_valid = false;
  double bearing = 0;   ///< angle between estimated and true bearing [rad]
  double dist_rel = 0;  ///< (d̂ − d) / d [-]
  double nees_nav = 0;  ///< 6-DoF NEES of (δv, δθ) [-]
};

inline Errors score(const VelocityAttitudeFeatureEstimator& est, const FlatTrajectory& traj,
                    const SensorConfig& cfg) {
  Errors out;
  const FilterState& s = *est.state();
  const Truth x = traj.at(toSeconds(s.utime));
  out.t = x.t;
  out.v_err = s.x.v_w - x.v_w;
  const Vec3 e_est = model::eulerZyxOf(s.x.q_wb);
  const Vec3 e_true = model::eulerZyxOf(x.q_wb);
  out.roll = wrapAngle(e_est[0] - e_true[0]);
  out.pitch = wrapAngle(e_est[1] - e_true[1]);
  out.yaw = wrapAngle(e_est[2] - e_true[2]);
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = x.v_w - s.x.v_w;
  e.tail<3>() = model::quatLog(x.q_wb * s.x.q_wb.conjugate());
  const Eigen::Matrix<double, 6, 6> P = s.P.topLeftCorner<6, 6>();
  out.nees_nav = e.dot(P.ldlt().solve(e));
  const auto m = est.estimate(s.utime);
  out.feature_valid = m->feature_valid;
  if (s.x.has_feature) {
    Vec3 n;
    double d;
    landmarkInCamera(x, cfg, &n, &d);
    const Vec3 n_hat = model::bearingOf(s.x.q_cl);
    out.bearing = std::atan2(n_hat.cross(n).norm(), n_hat.dot(n));
    out.dist_rel = (s.x.d - d) / d;
  }
  return out;
}

/// RMS accumulators over a window.
struct Rms {
  double sv = 0, sr = 0, sp = 0, sy = 0, sb = 0, sd = 0, nees = 0;
  int n = 0, nf = 0;
  double max_rp = 0, max_bearing = 0, max_dist_rel = 0;
  void add(const Errors& e) {
    sv += e.v_err.squaredNorm();
    sr += e.roll * e.roll;
    sp += e.pitch * e.pitch;
    sy += e.yaw * e.yaw;
    nees += e.nees_nav;
    max_rp = std::max({max_rp, std::abs(e.roll), std::abs(e.pitch)});
    ++n;
    if (e.feature_valid) {
      sb += e.bearing * e.bearing;
      sd += e.dist_rel * e.dist_rel;
      max_bearing = std::max(max_bearing, e.bearing);
      max_dist_rel = std::max(max_dist_rel, std::abs(e.dist_rel));
      ++nf;
    }
  }
  double velocity() const { return std::sqrt(sv / n); }  ///< RMS of |v error| [m/s]
  double roll() const { return std::sqrt(sr / n); }
  double pitch() const { return std::sqrt(sp / n); }
  double yaw() const { return std::sqrt(sy / n); }
  double bearing() const { return std::sqrt(sb / nf); }
  double distRel() const { return std::sqrt(sd / nf); }
  double meanNees() const { return nees / n; }
};

/// Feeds all events; after every IMU sample with utime in [eval_from, eval_to] calls `on_sample`.
inline void run(VelocityAttitudeFeatureEstimator& est, const std::vector<Event>& events,
                double eval_from, double eval_to,
                const std::function<void(const Event&)>& on_sample) {
  for (const Event& e : events) {
    feed(est, e);
    if (e.kind != Event::Kind::kImu || !est.initialised()) continue;
    const double t = toSeconds(e.imu.utime);
    if (t >= eval_from && t <= eval_to) on_sample(e);
  }
}

}  // namespace pcvpc::estimator::testing
