// Failsafe flights of the whole stack on the lockstep runner: a fault injected in the middle of
// the 8 m/s quarter circle (the fastest, most tilted part of the default mission) must end in a
// stop within the braking bound and a soft, level landing, judged on the simulator's true state
// (DESIGN §11: braking before levelling).
//
// The faults stand for what was seen in real-time flights: the estimator process stopped
// (SIGSTOP: the controller keeps publishing at 20 Hz from its last, frozen estimate, says
// MODE_FAILSAFE, and the autopilot brakes on its own velocity sensor) and a solver that fails on
// every call (the controller re-shifts its previous plan, then flies its velocity hold on its
// fresh estimate).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "pcvpc/control_cmd_t.hpp"
#include "pcvpc/controller/controller_node.hpp"
#include "pcvpc/controller/ocp_solver.hpp"
#include "pcvpc/estimator/estimator_node.hpp"
#include "pcvpc/node_health_t.hpp"
#include "pcvpc/perception/perception_node.hpp"
#include "pcvpc/reference_t.hpp"
#include "pcvpc/runner/lockstep.hpp"
#include "pcvpc/runner/stop_monitor.hpp"
#include "pcvpc/runner/trial.hpp"
#include "pcvpc/sim/simulator.hpp"
#include "pcvpc/sim/truth_channel.hpp"
#include "pcvpc/sim_status_t.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"
#include "pcvpc/truth_t.hpp"

namespace pcvpc::runner {
namespace {

/// Set by the flight's observer when the mission clock reaches the fault time.
using FaultSwitch = std::shared_ptr<bool>;

/// A node that stops dead once the fault is on: it neither handles inputs nor ticks, so nothing
/// it would publish reaches the bus — a process stopped with SIGSTOP, as its subscribers see it.
class FrozenOnFault : public transport::Node {
 public:
  FrozenOnFault(std::unique_ptr<transport::Node> inner, FaultSwitch fault)
      : inner_(std::move(inner)), fault_(std::move(fault)) {}
  std::string name() const override { return inner_->name(); }
  std::vector<std::string> inputChannels() const override { return inner_->inputChannels(); }
  void receive(const std::string& channel, const void* data, int size, std::int64_t now_utime,
               transport::Publisher& out) override {
    if (!*fault_) inner_->receive(channel, data, size, now_utime, out);
  }
  std::int64_t tickPeriodUs() const override { return inner_->tickPeriodUs(); }
  void tick(std::int64_t now_utime, transport::Publisher& out) override {
    if (!*fault_) inner_->tick(now_utime, out);
  }
  const transport::InputCounters& counters() const override { return inner_->counters(); }

 private:
  std::unique_ptr<transport::Node> inner_;
  FaultSwitch fault_;
};

/// The configured solver until the fault is on, then a solver that fails on every call.
class FailingOnFault : public controller::OcpSolver {
 public:
  FailingOnFault(std::unique_ptr<controller::OcpSolver> inner, FaultSwitch fault)
      : inner_(std::move(inner)), fault_(std::move(fault)) {}
  std::string name() const override { return "failing_on_fault"; }
  controller::SolveResult solve(controller::OcpProblem& problem, Eigen::VectorXd& U,
                                bool warm_started) override {
    if (!*fault_) return inner_->solve(problem, U, warm_started);
    controller::SolveResult r;
    r.status = controller::SolveStatus::kFailedShifted;
    r.nlopt_code = -1;
    r.message = "injected failure";
    return r;
  }

 private:
  std::unique_ptr<controller::OcpSolver> inner_;
  FaultSwitch fault_;
};

enum class Fault { kEstimatorFrozen, kSolverFails };

/// What the true state did after the fault.
struct FaultOutcome {
  bool fault_injected = false;
  double speed_at_fault_mps = 0.0;
  double tilt_at_fault_deg = 0.0;
  double max_tilt_before_fault_deg = 0.0;  ///< what the mission itself flew [deg]
  double max_tilt_after_fault_deg = 0.0;
  double level_after_s = -1.0;  ///< fault → first truth sample with tilt < 5° [s]
  bool touched_down = false;
  double touchdown_speed_mps = 0.0;  ///< downward speed at the last sample before contact [m/s]
  double touchdown_tilt_deg = 0.0;
  double fault_to_touchdown_s = 0.0;
  double touchdown_horizontal_mps = 0.0;  ///< at the last sample before contact [m/s]
  std::int8_t sim_state = sim_status_t::STATE_RUNNING;
  std::string sim_reason;
  std::vector<StopRecord> stops;  ///< runner::StopMonitor's account of the same flight
  int failsafe_commands = 0;  ///< CONTROL messages in MODE_FAILSAFE after the fault
  int velocity_hold_commands = 0;  ///< CONTROL messages in MODE_VELOCITY_HOLD after the fault
  double first_failsafe_after_s = -1.0;
  // The controller's and the autopilot's own account.
  std::int64_t controller_entries = 0, controller_exits = 0;
  controller::FailsafeCause controller_cause = controller::FailsafeCause::kNone;
  node_health_t sim_health;
};

double tiltDeg(const truth_t& t) {
  return model::tiltDeg(model::fromWxyz(t.q_wb));
}

/// Flies one pass of the 8 m/s quarter circle and injects `fault` when the mission clock is in
/// the middle of the arc (peak speed); runs until shortly after touchdown.
FaultOutcome flyWithFault(Fault fault) {
  TrialConfig tc;
  tc.mission = missionFor(sim::loadScenario("quarter_circle").atSpeed(8.0, 1));
  sim::Scenario scenario = tc.mission.scenario;
  scenario.seed = 1;
  // Only what would really break the vehicle ends the run: the landing itself is the test, so no
  // minimum altitude, and the drift is judged against the braking bound, not cut short by the
  // distance bound.
  scenario.bounds.min_altitude_m = 0.0;
  scenario.bounds.max_distance_m = 1000.0;
  const double fault_mission_s = 0.5 * tc.mission.eval.trajectory->duration();
  scenario.duration_s = fault_mission_s + 15.0;

  controller::ControllerParams cp = tc.stack.controller;
  cp.mission = tc.mission.mission;
  cp = withModelledLatency(cp);
  auto on = std::make_shared<bool>(false);

  constexpr std::int64_t kStart = 1'000'000'000;
  auto simulator = std::make_unique<sim::Simulator>(tc.stack.sim, scenario, kStart);
  const double clearance = tc.stack.sim.vehicle.ground_clearance_m;
  std::vector<std::unique_ptr<transport::Node>> nodes;
  nodes.push_back(std::make_unique<perception::PerceptionNode>(tc.stack.perception));
  std::unique_ptr<transport::Node> est =
      std::make_unique<estimator::EstimatorNode>(tc.stack.estimator);
  if (fault == Fault::kEstimatorFrozen) est = std::make_unique<FrozenOnFault>(std::move(est), on);
  nodes.push_back(std::move(est));
  std::unique_ptr<controller::OcpSolver> solver;
  if (fault == Fault::kSolverFails) {
    const controller::OcpProblem problem(cp.ocp, cp.camera_mount);
    solver = std::make_unique<FailingOnFault>(controller::makeSolver(cp.solver, problem), on);
  }
  auto controller_node = std::make_unique<controller::ControllerNode>(cp, std::move(solver));
  const controller::ControllerNode* ctrl = controller_node.get();
  nodes.push_back(std::move(controller_node));
  LockstepRunner runner(std::move(simulator), std::move(nodes), tc.stack.lockstep);

  FaultOutcome o;
  std::int64_t fault_utime = 0, touchdown_utime = 0;
  truth_t prev{};
  bool have_prev = false;
  transport::InputCounters decoded;
  StopMonitor stop_monitor(kStart, clearance);
  runner.setObserver([&](const std::string& ch, std::int64_t t, const void* data, int size) {
    stop_monitor.observe(ch, t, data, size);
    if (ch == transport::kReference && !*on) {
      const auto r = transport::decodeChecked<reference_t>(data, size, t, &decoded);
      if (r && r->mission_time_s >= fault_mission_s) {
        *on = true;
        fault_utime = t;
      }
    } else if (ch == sim::kSimTruth) {
      const auto m = transport::decodeChecked<truth_t>(data, size, t, &decoded);
      if (!m) return;
      const truth_t& tr = *m;
      const double tilt = tiltDeg(tr);
      if (!*on) o.max_tilt_before_fault_deg = std::max(o.max_tilt_before_fault_deg, tilt);
      if (*on) {
        if (!o.fault_injected) {
          o.fault_injected = true;
          o.speed_at_fault_mps = std::hypot(tr.v_w[0], tr.v_w[1]);
          o.tilt_at_fault_deg = tilt;
        }
        o.max_tilt_after_fault_deg = std::max(o.max_tilt_after_fault_deg, tilt);
        if (o.level_after_s < 0.0 && tilt < 5.0) o.level_after_s = 1e-6 * (t - fault_utime);
        if (!o.touched_down && have_prev && tr.p_w[2] <= clearance + 1e-9 &&
            prev.p_w[2] > clearance + 1e-9) {
          o.touched_down = true;
          o.touchdown_speed_mps = std::max(0.0, -prev.v_w[2]);
          o.touchdown_horizontal_mps = std::hypot(prev.v_w[0], prev.v_w[1]);
          o.touchdown_tilt_deg = tiltDeg(prev);
          touchdown_utime = t;
          o.fault_to_touchdown_s = 1e-6 * (t - fault_utime);
        }
      }
      prev = tr;
      have_prev = true;
    } else if (ch == transport::kControl && *on) {
      const auto c = transport::decodeChecked<control_cmd_t>(data, size, t, &decoded);
      const bool failsafe = c && (c->mode == control_cmd_t::MODE_FAILSAFE ||
                                  c->mode == control_cmd_t::MODE_VELOCITY_HOLD);
      if (failsafe && o.failsafe_commands + o.velocity_hold_commands == 0) {
        o.first_failsafe_after_s = 1e-6 * (t - fault_utime);
      }
      if (c && c->mode == control_cmd_t::MODE_FAILSAFE) ++o.failsafe_commands;
      if (c && c->mode == control_cmd_t::MODE_VELOCITY_HOLD) ++o.velocity_hold_commands;
    } else if (ch == transport::kSimStatus) {
      if (const auto s = transport::decodeChecked<sim_status_t>(data, size, t, &decoded)) {
        o.sim_state = s->state;
        o.sim_reason = s->reason;
      }
    }
  });
  while (runner.step()) {
    if (o.touched_down && runner.nowUtime() > touchdown_utime + 500000) break;
  }
  EXPECT_EQ(decoded.dropped(), 0);
  o.controller_entries = ctrl->modes().entries();
  o.controller_exits = ctrl->modes().exits();
  o.controller_cause = ctrl->modes().lastCause();
  o.sim_health = runner.simulator().health();
  o.stops = stop_monitor.stops();
  if (const auto& td = runner.simulator().lastTouchdown()) {
    // The simulator's own record of the contact (true state at the contact step).
    EXPECT_NEAR(td->speed_mps, o.touchdown_speed_mps, 0.05);
    EXPECT_NEAR(td->horizontal_speed_mps, o.touchdown_horizontal_mps, 0.05);
    EXPECT_FALSE(td->crash);
  }
  return o;
}

/// The stop DESIGN §11 asks of every failsafe with a velocity source: within the braking bound
/// from the true state at entry, a touchdown at ≤ 0.3 m/s horizontal, ≤ 0.8 m/s vertical and
/// level, the tilt below 60°, and never lower than 0.3 m before the landing descent.
void expectStopWithinTheBrakingBound(const FaultOutcome& o) {
  ASSERT_TRUE(o.fault_injected);
  // The fault hits the hard part of the arc: fast and banked.
  EXPECT_GT(o.speed_at_fault_mps, 6.0);
  EXPECT_GT(o.tilt_at_fault_deg, 20.0);
  EXPECT_NE(o.sim_state, +sim_status_t::STATE_FAILED) << o.sim_reason;
  ASSERT_TRUE(o.touched_down) << "no touchdown; sim: " << o.sim_reason;
  EXPECT_LE(o.touchdown_speed_mps, 0.8);
  EXPECT_LE(o.touchdown_horizontal_mps, 0.3);
  EXPECT_LT(o.touchdown_tilt_deg, 5.0);
  EXPECT_LT(o.max_tilt_after_fault_deg, 60.0);
  // Levelled once stopped, within the braking time of the fault's speed at 3 m/s² and a second.
  EXPECT_GE(o.level_after_s, 0.0);
  EXPECT_LT(o.level_after_s, o.speed_at_fault_mps / 3.0 + 1.0);
  // One stop, never resumed (the fault stays), that ends the flight on the ground.
  ASSERT_EQ(o.stops.size(), 1u);
  const StopRecord& st = o.stops.front();
  EXPECT_FALSE(st.resumed);
  EXPECT_TRUE(st.touched_down);
  EXPECT_LE(st.drift_m, st.brakingBoundM())
      << "from " << st.entry_speed_mps << " m/s at entry (" << st.entry_by << ")";
  EXPECT_GE(st.min_altitude_before_landing_m, 0.3);
  // The same truth stream, sampled at the contact within the monitor's ground band.
  EXPECT_NEAR(st.touchdown_horizontal_mps, o.touchdown_horizontal_mps, 0.05);
  // One failsafe, never left.
  EXPECT_EQ(o.controller_entries, 1);
  EXPECT_EQ(o.controller_exits, 0);
}

std::string describe(const FaultOutcome& o) {
  char b[400];
  std::snprintf(b, sizeof(b),
                "at fault %.2f m/s, tilt %.1f deg (mission max %.1f); failsafe CONTROL after %.2f "
                "s; max tilt %.1f deg, level after %.2f s; drift %.2f m (bound %.2f m); touchdown "
                "%.2f s later at %.2f m/s down, %.2f m/s horizontal, tilt %.1f deg; sim '%s'",
                o.speed_at_fault_mps, o.tilt_at_fault_deg, o.max_tilt_before_fault_deg,
                o.first_failsafe_after_s, o.max_tilt_after_fault_deg, o.level_after_s,
                o.stops.empty() ? NAN : o.stops.front().drift_m,
                o.stops.empty() ? NAN : o.stops.front().brakingBoundM(), o.fault_to_touchdown_s,
                o.touchdown_speed_mps, o.touchdown_horizontal_mps, o.touchdown_tilt_deg,
                o.sim_reason.c_str());
  return b;
}

TEST(FailsafeFlight, FrozenEstimatorMidArcStopsOnTheAutopilotsVelocitySensor) {
  const FaultOutcome o = flyWithFault(Fault::kEstimatorFrozen);
  std::printf("estimator frozen: %s\n", describe(o).c_str());
  expectStopWithinTheBrakingBound(o);
  // The estimate goes stale after stale_timeout_s (0.2 s); the next 20 Hz tick says so, and the
  // estimate itself being the cause, it hands the vehicle to the autopilot.
  EXPECT_LT(o.first_failsafe_after_s, 0.2 + 0.06);
  EXPECT_EQ(o.controller_cause, controller::FailsafeCause::kStaleEstimate);
  EXPECT_GT(o.failsafe_commands, 0);
  EXPECT_EQ(o.velocity_hold_commands, 0);
  EXPECT_EQ(o.stops.front().entry_by, "controller failsafe");
  // The autopilot brakes on what it still has: its own velocity sensor (the estimate is frozen).
  EXPECT_EQ(o.sim_health.failsafe_entries, 1);
  EXPECT_EQ(o.sim_health.failsafe_cause, +node_health_t::FAILSAFE_COMMANDED);
  EXPECT_EQ(o.sim_health.failsafe_law, +node_health_t::LAW_BRAKE_VELOCITY_SENSOR);
}

TEST(FailsafeFlight, SolverFailingMidArcStopsOnTheControllersVelocityHold) {
  const FaultOutcome o = flyWithFault(Fault::kSolverFails);
  std::printf("solver failing: %s\n", describe(o).c_str());
  expectStopWithinTheBrakingBound(o);
  // K = 5 failed solves: at most 6 estimates with new images (30 Hz), about 0.2 s.
  EXPECT_LT(o.first_failsafe_after_s, 0.25);
  EXPECT_EQ(o.controller_cause, controller::FailsafeCause::kSolverFailures);
  // The estimate is fresh: the controller flies the stop itself, the autopilot only follows.
  EXPECT_GT(o.velocity_hold_commands, 0);
  EXPECT_EQ(o.failsafe_commands, 0);
  EXPECT_EQ(o.stops.front().entry_by, "velocity hold");
  EXPECT_EQ(o.sim_health.failsafe_entries, 0);
}

}  // namespace
}  // namespace pcvpc::runner

namespace pcvpc::runner {
namespace {

// An estimator respawned as the quarter circle's second pass starts (3 passes at 8 m/s): the
// controller hands the vehicle to the autopilot while the new estimator aligns in flight
// (≈ 0.4 s), the autopilot brakes, and the mission resumes with the vehicle at about 60 % of its
// schedule's speed. Resumed at the schedule's speed, the cold solve met the velocity deficit with
// saturated rates, rolled the vehicle past 55° and lost the tag (5 consecutive solver failures
// followed, then a stop: resume_catch_up_accel_mps2 = 0 fails this test). The faults campaign's
// row restart_estimator flies this at random times; this is its worst case measured.
TEST(FailsafeFlight, AnEstimatorRespawnedAtThePassStartResumesWithTheTagInView) {
  for (const double a_catch : {2.0, 0.0}) {
    TrialConfig c;
    c.mission = missionFor(sim::loadScenario("quarter_circle").atSpeed(8.0, 3));
    c.mission.scenario.bounds.min_altitude_m = 0.0;
    c.stack.controller.resume_catch_up_accel_mps2 = a_catch;
    const double t0 = 5.0656;
    c.restarts = {NodeRestart{"estimator", t0, 0.1}};
    // As the campaign excuses it: the restart and 1 s of recovery.
    c.mission.eval.excused.push_back({t0, t0 + 1.1});
    const TrialOutcome o = runTrial(c);
    ASSERT_EQ(o.restarts, 1);
    if (a_catch == 0.0) {  // the old resume, for the record: it must still show the failure
      EXPECT_FALSE(o.summary.success && o.summary.max_true_fov_violation == 0.0)
          << "the failure this test guards against no longer shows without the catch-up";
      continue;
    }
    EXPECT_TRUE(o.summary.success) << o.summary.reason;
    EXPECT_EQ(o.summary.max_true_fov_violation, 0.0);
    EXPECT_LT(o.summary.max_tilt_deg, 55.0);
    ASSERT_EQ(o.stops.size(), 1u);
    EXPECT_TRUE(o.stops.front().resumed);
    ASSERT_TRUE(o.lateness_s.has_value());
    EXPECT_GT(*o.lateness_s, 0.0);  // what the ramp gives up, reported
    std::printf(
        "estimator respawned at %.4f s: tracking max %.3f m, tilt max %.1f deg, "
        "lateness %.3f s\n",
        t0, o.summary.tracking_max_m.value_or(NAN), o.summary.max_tilt_deg.value_or(NAN),
        *o.lateness_s);
  }
}

}  // namespace
}  // namespace pcvpc::runner
