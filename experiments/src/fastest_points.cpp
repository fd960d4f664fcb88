#include "pcvpc/experiments/fastest_points.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "pcvpc/experiments/fastest_arc.hpp"
#include "pcvpc/experiments/gate_sequence.hpp"
#include "pcvpc/experiments/success_rate.hpp"

namespace pcvpc::experiments {
namespace {

// The fastest arc's headline row: camera tilted up 20°, the thrust-limited reference 0.8 m/s²
// under the collective the controller commands (fastest_arc_flight_test).
constexpr double kArcUptiltDeg = 20.0;
constexpr double kArcMarginM_s2 = 0.8;
// The orbit experiment's target row.
constexpr double kOrbitRadiusM = 6.0;
constexpr double kOrbitSpeedMps = 6.0;
// The gate sequence's tilted-camera vehicle.
constexpr double kCourseUptiltDeg = 20.0;
constexpr double kCourseSpeedMps = 10.0;
constexpr double kCourseMarginM_s2 = 4.0;
// Gate reach 3: its approach is fastest 1–2.5 s after arming (the fault campaign's window).
constexpr double kGateReachMidApproachS = 1.75;

/// The reference's fastest point in mission time [t0, t1]: (time, horizontal speed). On a plateau
/// (an orbit's cruise) the middle of the samples within 1 % of the peak.
std::pair<double, double> fastestIn(const model::Trajectory& traj, double t0, double t1) {
  constexpr int kSamples = 4000;
  double peak = 0.0;
  std::vector<std::pair<double, double>> samples;
  for (int j = 0; j <= kSamples; ++j) {
    const double t = t0 + (t1 - t0) * j / kSamples;
    const model::Vec3 v = traj.sample(t).v_w;
    samples.emplace_back(t, std::hypot(v.x(), v.y()));
    peak = std::max(peak, samples.back().second);
  }
  double first = t1, last = t0;
  for (const auto& [t, v] : samples) {
    if (v < 0.99 * peak) continue;
    first = std::min(first, t);
    last = std::max(last, t);
  }
  // A plateau's middle; a single peak's own time (first == last up to a sample).
  double best_t = 0.5 * (first + last), best_v = 0.0;
  double best_d = 1e9;
  for (const auto& [t, v] : samples) {
    if (v < 0.99 * peak || std::abs(t - 0.5 * (first + last)) >= best_d) continue;
    best_d = std::abs(t - 0.5 * (first + last));
    best_t = t;
    best_v = v;
  }
  return {best_t, best_v};
}

/// Bounds for a stop: the landing reaches the ground, the drift is measured, not cut short.
void openBounds(runner::TrialConfig* c, double fault_mission_s, double after_fault_s) {
  sim::Scenario& s = c->mission.scenario;
  s.bounds.min_altitude_m = 0.0;
  s.bounds.max_distance_m = 1000.0;
  s.duration_s = sim::Scenario::kArmingS + 1.0 + fault_mission_s + after_fault_s;
  c->controller_log = false;
}

FastestPointCase trajectoryCase(std::string name, runner::TrialConfig c, int passes,
                                double after_fault_s) {
  FastestPointCase fc;
  fc.name = std::move(name);
  const model::Trajectory& traj = *c.mission.eval.trajectory;
  const double pass_s = traj.duration() / passes;
  // The middle pass of several (the vehicle has flown one at speed), else the only one.
  const int pass = passes / 2;
  std::tie(fc.fastest_mission_s, fc.fastest_speed_mps) =
      fastestIn(traj, pass * pass_s, (pass + 1) * pass_s);
  openBounds(&c, fc.fastest_mission_s, after_fault_s);
  fc.trial = std::move(c);
  return fc;
}

}  // namespace

std::vector<FastestPointCase> fastestPointCases(const ExperimentOptions& opt, int k,
                                                double after_fault_s) {
  std::vector<FastestPointCase> out;
  const model::CameraMount& mount = opt.stack.controller.camera_mount;

  {  // The default mission's hardest form: Table II's 8 m/s, three passes.
    const runner::Mission m =
        runner::missionFor(sim::loadScenario("quarter_circle").atSpeed(8.0, 3), mount);
    out.push_back(trajectoryCase("quarter_circle_8mps", randomisedTrial(opt, m, 8.0, true, k), 3,
                                 after_fault_s));
  }
  {  // The fastest arc's headline row.
    FastestArcRow row = fastestArcRow(opt, FastestArcVariant{kArcUptiltDeg, false},
                                      kArcMarginM_s2, 3, k + 1);
    out.push_back(trajectoryCase("fastest_arc", std::move(row.trials.at(k)), 3, after_fault_s));
  }
  {  // orbit_post at the orbit experiment's target radius and speed, virtual heading camera.
    sim::Scenario post = sim::loadScenario("orbit_post");
    post.mission.reference_limits.thrust_max_m_s2 = std::min(
        post.mission.reference_limits.thrust_max_m_s2, opt.stack.controller.ocp.collectiveMax());
    post.mission.orbit_radius_m = kOrbitRadiusM;
    const runner::Mission m = runner::missionFor(post.atSpeed(kOrbitSpeedMps, 1), mount);
    runner::TrialConfig c =
        randomisedTrial(opt, m, 100.0 * kOrbitRadiusM + kOrbitSpeedMps, true, k);
    out.push_back(trajectoryCase("orbit_post_6mps", std::move(c), 1, after_fault_s));
  }
  {  // The slalom with the camera tilted up, at that vehicle's 10 m/s cap.
    sim::Scenario s = sim::loadScenario("slalom_3_gates");
    s.mission.speed_mps = kCourseSpeedMps;
    s.mission.thrust_margin_m_s2 = kCourseMarginM_s2;
    s.deriveFromMission();
    s = withCameraUptilt(opt, s, kCourseUptiltDeg);  // its vehicle; randomisedTrial flies it
    const runner::Mission m =
        runner::missionFor(courseFlight(s), opt.stackFor(s).controller.camera_mount);
    out.push_back(trajectoryCase("slalom_uptilt_10mps", randomisedTrial(opt, m, 101.0, true, k), 1,
                                 after_fault_s));
  }
  {  // Gate reach 3, mid-approach.
    runner::TrialConfig c;
    c.stack = opt.stack;
    c.mission = runner::loadMission("gate_reach_3", mount);
    c.seed = opt.seed + static_cast<std::uint64_t>(k);
    FastestPointCase fc;
    fc.name = "gate_reach_3";
    fc.fastest_mission_s = kGateReachMidApproachS;
    fc.window_s = 1.5;
    openBounds(&c, fc.fastest_mission_s, after_fault_s);
    fc.trial = std::move(c);
    out.push_back(std::move(fc));
  }
  return out;
}

}  // namespace pcvpc::experiments
