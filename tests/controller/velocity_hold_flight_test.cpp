// The controller's failsafe flown on the project's simulator plant (sim::Simulator: rigid body,
// rotor lag, drag, the autopilot's rate loop and mixer, ground contact), the ControllerNode
// seeing an ideal estimate (true velocity and attitude, bearing and distance from geometry): a
// vehicle at 8 m/s loses the feature. The velocity hold must stop it within the distance a
// 3 m/s² brake needs, v²/(2·3) + 1 m, from where the failsafe began, and land it gently.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <vector>

#include "model_loop.hpp"
#include "pcvpc/controller/controller_node.hpp"
#include "pcvpc/sim/simulator.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/publisher.hpp"

namespace pcvpc::controller {
namespace {

/// Succeeds with the warm start unchanged (hover from a cold start): the mission flown before
/// the fault is not what is tested, only that the controller was flying plans when it happened.
class HoverSolver : public OcpSolver {
 public:
  std::string name() const override { return "hover"; }
  SolveResult solve(OcpProblem& /*problem*/, Eigen::VectorXd& /*U*/, bool /*warm*/) override {
    return SolveResult();
  }
};

struct FlightResult {
  bool entered = false;
  Vec3 entry_p_w = Vec3::Zero();  ///< true position at the first MODE_VELOCITY_HOLD command
  double entry_speed_mps = 0.0;   ///< true horizontal speed there
  double max_distance_m = 0.0;    ///< farthest horizontal distance from the entry point after it
  double max_tilt_deg = 0.0;      ///< after the entry
  double min_altitude_before_descent_m = 1e9;
  std::optional<Vec3> touchdown_v_w;  ///< true velocity just before ground contact
  int last_mode = -1, last_phase = -1;
  double landed_after_s = -1.0;  ///< first PHASE_LANDED command, after the entry
  std::vector<std::string> log;
};

/// Flies `duration_s`; the feature is lost `fault_s` after the start and never comes back.
FlightResult flyFeatureLoss(double speed_mps, double fault_s, double duration_s) {
  ControllerParams cp;
  cp.predict_solve_time = false;  // no wall clock in a test
  ControllerNode node(cp, std::make_unique<HoverSolver>());
  FlightResult r;
  node.setLog([&r](const std::string& line) { r.log.push_back(line); });

  sim::SimParams sp;
  sim::Scenario sc;
  sc.duration_s = duration_s + 1.0;
  sc.bounds.min_altitude_m = 0.0;  // it is meant to land
  sc.bounds.max_distance_m = 1000.0;
  sc.initial.p_w = Vec3(-30.0, 0.0, 3.0);
  sc.initial.v_w = Vec3(speed_mps, 0.0, 0.0);
  // Pitched forward as in cruise: the brake has to tilt the other way first.
  sc.initial.q_wb = model::Quat(Eigen::AngleAxisd(10.0 * M_PI / 180.0, Vec3::UnitY()));
  const std::int64_t t0 = 1'000'000;
  sim::Simulator simulator(sp, sc, t0);
  simulator.setCameraEnabled(false);
  transport::CallbackPublisher sensors([](const std::string&, const void*, int) {});

  std::int64_t now = t0;
  transport::CallbackPublisher commands([&](const std::string& ch, const void* data, int size) {
    if (ch != transport::kControl) return;
    transport::InputCounters counters;
    const auto c = transport::decodeChecked<control_cmd_t>(data, size, now, &counters);
    ASSERT_TRUE(c.has_value());
    simulator.applyControl(*c, now);
    const sim::VehicleState& s = simulator.state();
    if (c->mode == control_cmd_t::MODE_VELOCITY_HOLD && !r.entered) {
      r.entered = true;
      r.entry_p_w = s.p_w;
      r.entry_speed_mps = s.v_w.head<2>().norm();
    }
    if (c->failsafe_phase == control_cmd_t::PHASE_LANDED && r.landed_after_s < 0.0) {
      r.landed_after_s = 1e-6 * static_cast<double>(now - t0);
    }
    r.last_mode = c->mode;
    r.last_phase = c->failsafe_phase;
  });

  const std::int64_t end = t0 + std::llround(duration_s * 1e6);
  bool was_on_ground = simulator.state().on_ground;
  Vec3 v_before = simulator.state().v_w;
  for (; now <= end; now += 1000) {  // the sim's 1 kHz physics grid
    simulator.advanceTo(now, sensors);
    const sim::VehicleState& s = simulator.state();
    if (s.on_ground && !was_on_ground && !r.touchdown_v_w) r.touchdown_v_w = v_before;
    was_on_ground = s.on_ground;
    v_before = s.v_w;
    if (r.entered) {
      r.max_distance_m = std::max(r.max_distance_m, (s.p_w - r.entry_p_w).head<2>().norm());
      r.max_tilt_deg = std::max(r.max_tilt_deg, model::tiltDeg(s.q_wb));
      if (!node.velocityHold().landingCommitted()) {
        r.min_altitude_before_descent_m = std::min(r.min_altitude_before_descent_m, s.p_w.z());
      }
    }
    const std::int64_t rel = now - t0;
    if (rel % 10000 == 0) {  // STATE_ESTIMATE at 100 Hz, ideal
      const State x =
          bench::stateFromGeometry(s.p_w, s.v_w, s.q_wb, sc.landmark.p_w, cp.camera_mount);
      state_estimate_t e{};
      e.utime = now;
      for (int i = 0; i < 3; ++i) e.v_w[i] = x[i];
      for (int i = 0; i < 4; ++i) e.q_wb[i] = x[3 + i];
      for (int i = 0; i < 3; ++i) e.omega_b[i] = s.omega_b[i];
      for (int i = 0; i < 4; ++i) e.q_cl[i] = x[7 + i];
      e.distance = x[11];
      e.feature_valid = rel < std::llround(fault_s * 1e6);
      e.image_utime = now;
      node.handleEstimate(e, now, commands);
    }
    if (rel % node.tickPeriodUs() == 0) node.tick(now, commands);
  }
  return r;
}

TEST(VelocityHoldFlight, AVehicleAtEightMetresPerSecondLosingTheFeatureStopsAndLands) {
  const FlightResult r = flyFeatureLoss(8.0, 0.2, 16.0);
  ASSERT_TRUE(r.entered) << "no MODE_VELOCITY_HOLD command";
  const double v = r.entry_speed_mps;
  EXPECT_GT(v, 7.5);
  const double bound_m = v * v / (2.0 * 3.0) + 1.0;  // a 3 m/s² brake, plus 1 m
  std::printf(
      "[ measured ] entry %.2f m/s: stopped within %.2f m (bound %.2f), max tilt %.1f deg, "
      "lowest before the descent %.2f m, PHASE_LANDED %.2f s after the start\n",
      v, r.max_distance_m, bound_m, r.max_tilt_deg, r.min_altitude_before_descent_m,
      r.landed_after_s);
  EXPECT_LT(r.max_distance_m, bound_m);
  EXPECT_LT(r.max_tilt_deg, 60.0);
  EXPECT_GT(r.min_altitude_before_descent_m, 3.0 - 0.5);  // altitude held while braking
  ASSERT_TRUE(r.touchdown_v_w.has_value()) << "never touched down";
  std::printf("[ measured ] touchdown at %.3f m/s horizontal, %.3f m/s vertical\n",
              r.touchdown_v_w->head<2>().norm(), r.touchdown_v_w->z());
  EXPECT_LE(r.touchdown_v_w->head<2>().norm(), 0.3);
  EXPECT_LE(std::abs(r.touchdown_v_w->z()), 0.8);
  // The controller saw the touchdown and idles the rotors.
  EXPECT_EQ(r.last_mode, int{control_cmd_t::MODE_VELOCITY_HOLD});
  EXPECT_EQ(r.last_phase, int{control_cmd_t::PHASE_LANDED});
  EXPECT_GT(r.landed_after_s, 0.0);
  bool said_braking = false;
  for (const auto& line : r.log)
    said_braking |= line.find("velocity hold: braking from") != std::string::npos;
  EXPECT_TRUE(said_braking);
}

}  // namespace
}  // namespace pcvpc::controller
