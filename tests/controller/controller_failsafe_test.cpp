// ControllerNode and its failsafe decisions, with a scripted solver: when it declares a failsafe
// (K failed solves, the estimator's stale flags, an unusable reference, the feature lost), who
// flies it (its velocity hold, MODE_VELOCITY_HOLD, on a fresh estimate; the autopilot,
// MODE_FAILSAFE, when the estimate itself failed), that it cold-starts the solver before flying
// again — but never once the velocity hold descends —, and that every entry and exit is logged and
// counted in NODE_HEALTH. The state machine's own sequences are in mode_manager_test.cpp, the
// law's in velocity_hold_test.cpp.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "model_loop.hpp"
#include "pcvpc/controller/controller_node.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/publisher.hpp"

namespace pcvpc::controller {
namespace {

constexpr std::int64_t kT0 = 5000000;

/// What the test tells the solver and what the solver saw.
struct Script {
  bool fail = false;
  std::vector<bool> warm_started;  ///< per call
};

/// Succeeds with the warm start unchanged (a hover in front of the landmark stays feasible), or
/// fails, as scripted.
class ScriptedSolver : public OcpSolver {
 public:
  explicit ScriptedSolver(std::shared_ptr<Script> s) : s_(std::move(s)) {}
  std::string name() const override { return "scripted"; }
  SolveResult solve(OcpProblem& /*problem*/, Eigen::VectorXd& /*U*/, bool warm) override {
    s_->warm_started.push_back(warm);
    SolveResult r;
    if (s_->fail) {
      r.status = SolveStatus::kFailedShifted;
      r.nlopt_code = -1;
      r.message = "scripted failure";
    }
    return r;
  }

 private:
  std::shared_ptr<Script> s_;
};

/// A hovering estimate at p_w, level, in front of `landmark_p_w`.
state_estimate_t estimateAt(std::int64_t utime, const Vec3& p_w, const Vec3& landmark_p_w,
                            std::int32_t flags = 0) {
  const ControllerParams p;
  const State x = bench::stateFromGeometry(p_w, Vec3::Zero(), model::Quat::Identity(), landmark_p_w,
                                           p.camera_mount);
  state_estimate_t e{};
  e.utime = utime;
  for (int i = 0; i < 3; ++i) e.v_w[i] = x[i];
  for (int i = 0; i < 4; ++i) e.q_wb[i] = x[3 + i];
  for (int i = 0; i < 4; ++i) e.q_cl[i] = x[7 + i];
  e.distance = x[11];
  e.feature_valid = true;
  e.image_utime = utime;
  e.flags = flags;
  return e;
}

/// A node with the scripted solver whose log lines are collected.
// The scripted solver stands for every solve the controller makes: without the L1-penalty
// fallback (solver_test.cpp), a scripted failure is a failed solve.
ControllerParams withoutPenaltyFallback(ControllerParams p) {
  p.solver.penalty_fallback = false;
  return p;
}

struct Rig {
  explicit Rig(ControllerParams p = ControllerParams())
      : script(std::make_shared<Script>()),
        node(withoutPenaltyFallback(p), std::make_unique<ScriptedSolver>(script)),
        landmark(6.0, 0.0, 3.0) {  // the controller itself only sees landmark-relative geometry
    // Failsafe lines to `log`, the one arming line to `armed`.
    node.setLog([this](const std::string& line) {
      (line.find("armed") != std::string::npos ? armed : log).push_back(line);
    });
  }
  /// An estimate taken and handled at t (it may solve and publish at once).
  void estimate(std::int64_t t, std::int32_t flags = 0, bool feature_valid = true) {
    state_estimate_t e = estimateAt(t, Vec3(-2, 0, 3), landmark, flags);
    e.feature_valid = feature_valid;
    node.handleEstimate(e, t, pub);
  }
  /// Lines that speak of a failsafe entry, exit or law (not the velocity hold's phases).
  std::vector<std::string> failsafeLines() const {
    std::vector<std::string> out;
    for (const auto& l : log) {
      if (l.find("failsafe") != std::string::npos) out.push_back(l);
    }
    return out;
  }
  int mode(std::int64_t t) const { return node.commandAt(t).mode; }

  std::shared_ptr<Script> script;
  ControllerNode node;
  Vec3 landmark;
  transport::RecordingPublisher pub;
  std::vector<std::string> log;
  std::vector<std::string> armed;
};

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(ControllerFailsafe, KConsecutiveSolverFailuresThenAColdSolveBeforeFlyingAgain) {
  Rig r;
  const int k = r.node.params().failsafe.max_solver_failures;
  ASSERT_EQ(k, 5);
  std::int64_t t = kT0;
  r.estimate(t);
  EXPECT_EQ(r.mode(t), int{control_cmd_t::MODE_MPC});
  EXPECT_TRUE(r.log.empty());     // idle → active is not a failsafe transition ...
  ASSERT_EQ(r.armed.size(), 1u);  // ... but the mission clock starting is said once
  EXPECT_TRUE(contains(r.armed[0], "first cold solve succeeded")) << r.armed[0];
  r.script->fail = true;
  for (int i = 1; i < k; ++i) {
    r.estimate(t += 40000);
    EXPECT_EQ(r.mode(t), int{control_cmd_t::MODE_PLAN_HOLD}) << i;  // the shifted plan
  }
  r.estimate(t += 40000);  // the K-th
  // The estimate is fresh: the controller flies the failsafe (at rest, level hover thrust).
  const control_cmd_t c = r.node.commandAt(t);
  EXPECT_EQ(c.mode, int{control_cmd_t::MODE_VELOCITY_HOLD});
  EXPECT_NEAR(c.thrust, model::kGravity, 1e-9);
  EXPECT_EQ(r.node.modes().cause(), FailsafeCause::kSolverFailures);
  EXPECT_EQ(r.node.modes().law(), FailsafeLaw::kVelocityHold);
  ASSERT_EQ(r.failsafeLines().size(), 1u);
  const std::string entry = r.failsafeLines()[0];
  EXPECT_TRUE(contains(entry, "failsafe entered")) << entry;
  EXPECT_TRUE(contains(entry, "consecutive solver failures")) << entry;
  EXPECT_TRUE(contains(entry, "velocity hold: braking from 0.0 m/s")) << entry;
  EXPECT_FALSE(contains(entry, "autopilot")) << entry;
  node_health_t h = r.node.health(t, 0);
  EXPECT_EQ(h.node, "controller");
  EXPECT_EQ(h.failsafe_entries, 1);
  EXPECT_EQ(h.failsafe_exits, 0);
  EXPECT_EQ(h.failsafe_cause, +node_health_t::FAILSAFE_SOLVER_FAILURES);
  EXPECT_EQ(h.failsafe_law, +node_health_t::LAW_CONTROLLER_VELOCITY_HOLD);
  // Still failing: stays; the solves in failsafe are cold (from hover), not shifted again.
  const std::size_t before = r.script->warm_started.size();
  r.estimate(t += 40000);
  EXPECT_EQ(r.mode(t), int{control_cmd_t::MODE_VELOCITY_HOLD});
  r.script->fail = false;
  r.estimate(t += 40000);
  ASSERT_EQ(r.script->warm_started.size(), before + 2);
  EXPECT_FALSE(r.script->warm_started[before]);
  EXPECT_FALSE(r.script->warm_started[before + 1]);
  EXPECT_EQ(r.mode(t), int{control_cmd_t::MODE_MPC});  // flying the cold solve's plan
  EXPECT_FALSE(r.node.velocityHold().engaged());
  ASSERT_EQ(r.failsafeLines().size(), 2u);
  EXPECT_TRUE(contains(r.failsafeLines()[1], "failsafe left")) << r.failsafeLines()[1];
  h = r.node.health(t, 0);
  EXPECT_EQ(h.failsafe_entries, 1);
  EXPECT_EQ(h.failsafe_exits, 1);
  EXPECT_EQ(h.failsafe_cause, +node_health_t::FAILSAFE_SOLVER_FAILURES);  // the last one's
  r.estimate(t += 40000);
  EXPECT_TRUE(r.script->warm_started.back());  // warm again from the fresh plan
  // The published CONTROL stream said VELOCITY_HOLD exactly while the node was in it, with its
  // phase, and PHASE_NONE otherwise.
  int hold_published = 0;
  for (const auto& rec : r.pub.records) {
    if (rec.channel != transport::kControl) continue;
    control_cmd_t m;
    m.decode(rec.data.data(), 0, static_cast<int>(rec.data.size()));
    EXPECT_NE(m.mode, int{control_cmd_t::MODE_FAILSAFE});
    hold_published += m.mode == control_cmd_t::MODE_VELOCITY_HOLD ? 1 : 0;
    EXPECT_EQ(m.failsafe_phase != control_cmd_t::PHASE_NONE,
              m.mode == control_cmd_t::MODE_VELOCITY_HOLD);
  }
  EXPECT_EQ(hold_published, 2);  // on the K-th failed solve and the next one
}

TEST(ControllerFailsafe, EstimatorStaleFlagsImuAtOnceVelocityAndHeadingOnlyTogetherAndLater) {
  Rig r;
  std::int64_t t = kT0;
  r.estimate(t);
  // Velocity alone, then heading alone, stale for a second each: the estimate stays observable.
  for (int i = 0; i < 25; ++i) r.estimate(t += 40000, state_estimate_t::FLAG_VELOCITY_STALE);
  for (int i = 0; i < 25; ++i) r.estimate(t += 40000, state_estimate_t::FLAG_HEADING_STALE);
  EXPECT_NE(r.mode(t), int{control_cmd_t::MODE_FAILSAFE});
  // Both: tolerated for velocity_heading_stale_s (0.5 s).
  const std::int32_t both =
      state_estimate_t::FLAG_VELOCITY_STALE | state_estimate_t::FLAG_HEADING_STALE;
  const std::int64_t both_from = t + 40000;
  while (t + 40000 <= both_from + 480000) r.estimate(t += 40000, both);
  EXPECT_NE(r.mode(t), int{control_cmd_t::MODE_FAILSAFE}) << (t - both_from);
  r.estimate(t += 40000, both);  // 0.52 s
  EXPECT_EQ(r.mode(t), int{control_cmd_t::MODE_FAILSAFE});
  EXPECT_EQ(r.node.modes().cause(), FailsafeCause::kVelocityHeadingStale);
  r.estimate(t += 40000, state_estimate_t::FLAG_HEADING_STALE);  // velocity back: leaves
  EXPECT_EQ(r.mode(t), int{control_cmd_t::MODE_MPC});
  // The IMU stale: at once.
  r.estimate(t += 40000, state_estimate_t::FLAG_IMU_STALE);
  EXPECT_EQ(r.mode(t), int{control_cmd_t::MODE_FAILSAFE});
  EXPECT_EQ(r.node.modes().cause(), FailsafeCause::kImuStale);
  EXPECT_EQ(r.node.health(t, 0).failsafe_cause, +node_health_t::FAILSAFE_IMU_STALE);
  EXPECT_EQ(r.node.health(t, 0).failsafe_entries, 2);
  EXPECT_EQ(r.node.health(t, 0).failsafe_exits, 1);
}

TEST(ControllerFailsafe, AReferenceBehindTheCameraIsAFailsafeAndIsNotPublished) {
  // The fixed-heading circle about (0, 0, 3) with the landmark at its centre: once the horizon
  // reaches the circle's +x half, the reference point is behind the virtual camera.
  ControllerParams p;
  p.mission.type = "trajectory";
  p.mission.arc.radius_m = 4.0;  // centred on the landmark, from its −x side, heading 0
  p.mission.arc.phi_start_rad = M_PI;
  p.mission.arc.phi_end_rad = -M_PI;
  p.mission.arc.heading = "fixed";
  p.mission.speed_mps = 2.0;
  p.mission.ramp_fraction = 0.15;
  const Vec3 landmark(0, 0, 3);
  p.predict_solve_time = false;  // the plan starts at the estimate: the mission time is exact
  Rig r(p);
  const ReferenceGenerator& gen = r.node.mpc().referenceGenerator();
  HorizonReference ref;
  std::int64_t t = kT0;
  int plans = 0, refs = 0;
  auto published = [&](const char* channel) {
    int n = 0;
    for (const auto& rec : r.pub.records) n += rec.channel == channel ? 1 : 0;
    return n;
  };
  double entered_at = -1.0;
  for (int i = 0; i < 400 && entered_at < 0.0; ++i) {
    const double mission_s = 1e-6 * static_cast<double>(t - kT0);
    const bool usable = gen.generate(mission_s, p.ocp.horizon, p.ocp.dt_s, &ref);
    plans = published(transport::kMpcPlan);
    refs = published(transport::kReference);
    r.node.handleEstimate(estimateAt(t, Vec3(-4, 0, 3), landmark), t, r.pub);
    if (r.mode(t) == control_cmd_t::MODE_VELOCITY_HOLD) {  // a fresh estimate: flown here
      entered_at = mission_s;
      EXPECT_FALSE(usable) << mission_s;  // the oracle agrees: the reference is unusable
      EXPECT_EQ(published(transport::kMpcPlan), plans);  // nothing solved, nothing shown
      EXPECT_EQ(published(transport::kReference), refs);
    } else {
      EXPECT_TRUE(usable) << mission_s;
    }
    t += 100000;
  }
  ASSERT_GT(entered_at, 0.0);
  EXPECT_EQ(r.node.modes().cause(), FailsafeCause::kInvalidReference);
  EXPECT_EQ(r.node.health(t, 0).failsafe_cause, +node_health_t::FAILSAFE_INVALID_REFERENCE);
  EXPECT_EQ(r.node.mpc().failures(), 0);  // not a solver failure
}

TEST(ControllerFailsafe, AFeatureLostIsFlownByTheVelocityHoldAndTheMissionResumesBeforeTheDescent) {
  Rig r;
  std::int64_t t = kT0;
  r.estimate(t);
  ASSERT_EQ(r.mode(t), int{control_cmd_t::MODE_MPC});
  const std::int64_t solves = r.node.solves();
  // 1 s without the feature (less than hover_s after the stop): hovering, nothing solved.
  for (int i = 0; i < 25; ++i) {
    r.estimate(t += 40000, 0, false);
    ASSERT_EQ(r.mode(t), int{control_cmd_t::MODE_VELOCITY_HOLD}) << i;
  }
  EXPECT_EQ(r.node.solves(), solves);
  EXPECT_EQ(r.node.commandAt(t).failsafe_phase, int{control_cmd_t::PHASE_HOVER});
  EXPECT_EQ(r.node.modes().cause(), FailsafeCause::kFeatureLost);
  // The feature back: a cold solve resumes the mission.
  r.estimate(t += 40000);
  EXPECT_EQ(r.mode(t), int{control_cmd_t::MODE_MPC});
  EXPECT_FALSE(r.script->warm_started.back());
  EXPECT_EQ(r.node.health(t, 0).failsafe_exits, 1);
  EXPECT_FALSE(r.node.velocityHold().engaged());
}

TEST(ControllerFailsafe, OnceTheVelocityHoldDescendsTheVehicleLandsAndTheMissionDoesNotResume) {
  Rig r;
  const FailsafeParams& fp = r.node.params().failsafe;
  std::int64_t t = kT0;
  r.estimate(t);
  ASSERT_EQ(r.mode(t), int{control_cmd_t::MODE_MPC});
  const std::int64_t lost_at = t + 40000;
  while (t < lost_at + std::llround((fp.hover_s + 0.2) * 1e6)) r.estimate(t += 40000, 0, false);
  ASSERT_EQ(r.node.commandAt(t).failsafe_phase, int{control_cmd_t::PHASE_DESCEND});
  bool said = false;
  for (const auto& l : r.log) said |= contains(l, "the mission no longer resumes");
  EXPECT_TRUE(said);
  // The feature back: its cause clears, but the vehicle lands; nothing is solved any more (so no
  // fresh plan either: the plan-exhausted cause is what holds).
  const std::int64_t solves = r.node.solves();
  for (int i = 0; i < 10; ++i) {
    r.estimate(t += 40000);
    ASSERT_EQ(r.mode(t), int{control_cmd_t::MODE_VELOCITY_HOLD}) << i;
  }
  EXPECT_EQ(r.node.modes().holdingCause(), FailsafeCause::kPlanExhausted);
  EXPECT_EQ(r.node.solves(), solves);
  EXPECT_EQ(r.node.health(t, 0).failsafe_exits, 0);
  // The estimates say the vehicle does not move down although descent is commanded (it sits on
  // the ground): landed, rotors idle.
  for (int i = 0; i < 50 && r.node.commandAt(t).failsafe_phase != control_cmd_t::PHASE_LANDED;
       ++i) {
    r.estimate(t += 40000);
  }
  const control_cmd_t landed = r.node.commandAt(t);
  EXPECT_EQ(landed.failsafe_phase, int{control_cmd_t::PHASE_LANDED});
  EXPECT_EQ(landed.thrust, r.node.params().ocp.thrust_min_m_s2);
  EXPECT_EQ(landed.omega_b[0], 0.0);
  EXPECT_EQ(landed.omega_b[1], 0.0);
  EXPECT_EQ(landed.omega_b[2], 0.0);
  // Landed no earlier than the descent's settling time 3 / k_z + landed_time_s after it began.
  const double descend_s =
      1e-6 * static_cast<double>(r.node.velocityHold().phaseStartUtime() - lost_at);
  EXPECT_GT(descend_s, fp.hover_s + 3.0 / fp.vertical_speed_gain_1_s + fp.landed_time_s - 0.05);
}

TEST(ControllerFailsafe, TheEstimateFailingDuringTheVelocityHoldHandsItToTheAutopilotAndBack) {
  Rig r;
  std::int64_t t = kT0;
  r.estimate(t);
  for (int i = 0; i < 5; ++i) r.estimate(t += 40000, 0, false);
  ASSERT_EQ(r.mode(t), int{control_cmd_t::MODE_VELOCITY_HOLD});
  ASSERT_EQ(r.node.commandAt(t).failsafe_phase, int{control_cmd_t::PHASE_HOVER});
  const std::int64_t hover_from = r.node.velocityHold().phaseStartUtime();
  // The IMU stale: the estimate itself failed, the autopilot's last resort.
  r.estimate(t += 40000, state_estimate_t::FLAG_IMU_STALE, false);
  EXPECT_EQ(r.mode(t), int{control_cmd_t::MODE_FAILSAFE});
  EXPECT_EQ(r.node.commandAt(t).failsafe_phase, int{control_cmd_t::PHASE_NONE});
  EXPECT_EQ(r.node.modes().law(), FailsafeLaw::kAutopilot);
  EXPECT_EQ(r.node.health(t, 0).failsafe_law, +node_health_t::LAW_NONE);
  EXPECT_TRUE(contains(r.log.back(), "the autopilot's last resort flies")) << r.log.back();
  // The velocity alone stale: the hold has nothing to brake on either.
  r.estimate(t += 40000, state_estimate_t::FLAG_VELOCITY_STALE, false);
  EXPECT_EQ(r.mode(t), int{control_cmd_t::MODE_FAILSAFE});
  // Fresh again (feature still lost): the velocity hold flies on, its phase kept.
  r.estimate(t += 40000, 0, false);
  EXPECT_EQ(r.mode(t), int{control_cmd_t::MODE_VELOCITY_HOLD});
  EXPECT_EQ(r.node.commandAt(t).failsafe_phase, int{control_cmd_t::PHASE_HOVER});
  EXPECT_EQ(r.node.velocityHold().phaseStartUtime(), hover_from);
  EXPECT_EQ(r.node.health(t, 0).failsafe_law, +node_health_t::LAW_CONTROLLER_VELOCITY_HOLD);
  EXPECT_EQ(r.node.health(t, 0).failsafe_entries, 1);  // one failsafe, two laws
  // A stale estimate entered directly: MODE_FAILSAFE, and the entry line says who flies it.
  Rig s;
  s.estimate(kT0);
  EXPECT_EQ(s.mode(kT0 + 250000), int{control_cmd_t::MODE_FAILSAFE});
  s.node.publishCommand(kT0 + 250000, s.pub);
  ASSERT_EQ(s.failsafeLines().size(), 1u);
  EXPECT_TRUE(contains(s.failsafeLines()[0], "stale estimate")) << s.failsafeLines()[0];
  EXPECT_TRUE(contains(s.failsafeLines()[0], "the autopilot's last resort flies"))
      << s.failsafeLines()[0];
}

}  // namespace
}  // namespace pcvpc::controller
