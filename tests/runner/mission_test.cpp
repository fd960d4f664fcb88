// One description of a flight: the controller's mission and the evaluation derived from a scenario
// file, by the runners and by the tool ./pcvpc fly uses (pcvpc_mission_config).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "pcvpc/controller/reference_generator.hpp"
#include "pcvpc/model/bearing.hpp"
#include "pcvpc/params/params.hpp"
#include "pcvpc/runner/trial.hpp"

namespace pcvpc::runner {
namespace {

using model::Vec2;
using model::Vec3;

TEST(Mission, TheControllersMissionIsTheScenariosAndHoldsNoWorldPosition) {
  const sim::Scenario s = sim::loadScenario("quarter_circle").atSpeed(6.0, 2);
  const Mission m = missionFor(s);
  EXPECT_EQ(params::toYaml(m.mission), params::toYaml(s.mission));
  // Moving the landmark (and the vehicle with it) changes nothing the controller receives.
  sim::Scenario moved = s;
  moved.landmark.p_w += Vec3(-30.0, 12.0, 4.0);
  moved.deriveFromMission();
  EXPECT_LT((moved.initial.p_w - s.initial.p_w - Vec3(-30.0, 12.0, 4.0)).norm(), 1e-9);
  EXPECT_EQ(params::toYaml(missionFor(moved).mission), params::toYaml(m.mission));
  // The evaluation's trajectory is the world one: the start is where the sim starts.
  ASSERT_NE(m.eval.trajectory, nullptr);
  EXPECT_LT((m.eval.trajectory->sample(0.0).p_w - s.initial.p_w).norm(), 1e-12);
  EXPECT_EQ(m.eval.scenario, "quarter_circle");
}

TEST(Mission, PerceptionIsGivenTheScenariosTagsWithTheTargetFirst) {
  perception::PerceptionParams base;
  base.quad_decimate = 3.0;  // untouched
  const perception::PerceptionParams p = perceptionFor(sim::loadScenario("slalom_3_gates"), base);
  EXPECT_EQ(p.accepted_ids, (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(p.tag_sizes_m, (std::vector<double>{0.8, 0.8, 0.8}));
  EXPECT_EQ(p.targetId(), 1);
  EXPECT_EQ(p.quad_decimate, 3.0);
  EXPECT_NO_THROW(p.validate());
  // Another order makes another landmark's first tag the target.
  sim::Scenario s = sim::loadScenario("slalom_3_gates");
  s.landmark_order = {"gate_3", "gate_1"};
  s.deriveFromMission();
  EXPECT_EQ(perceptionFor(s, base).targetId(), 3);
  EXPECT_LT((s.landmark.p_w - s.landmarks[2].tagPose(0).p_w).norm(), 1e-12);
  // The single landmark: form leaves perception's own ids and size.
  const perception::PerceptionParams single =
      perceptionFor(sim::loadScenario("gate_reach_1"), base);
  EXPECT_EQ(params::toYaml(single), params::toYaml(base));
}

TEST(Mission, ALandmarkOfSeveralTagsBecomesPerceptionsBundleAndTheMissionsCentre) {
  const sim::Scenario s = sim::loadScenario("orbit_post");
  const perception::PerceptionParams p = perceptionFor(s, perception::PerceptionParams());
  EXPECT_EQ(p.accepted_ids, (std::vector<int>{20, 21, 22, 23}));
  EXPECT_EQ(p.bundle_ids, (std::vector<int>{20, 21, 22, 23}));
  EXPECT_NO_THROW(p.validate());
  const std::vector<perception::BundleTag> b = p.bundleTags();
  ASSERT_EQ(b.size(), 4u);
  for (std::size_t i = 0; i < b.size(); ++i) {
    // Each tag's pose in W through the bundle equals the scenario's (Landmark::tagPose).
    const sim::LandmarkPose w = s.landmarks[0].tagPose(i);
    EXPECT_LT((s.landmarks[0].p_w + s.landmarks[0].q_wl * b[i].p_l - w.p_w).norm(), 1e-12);
    EXPECT_LT((s.landmarks[0].q_wl * b[i].q_lt).angularDistance(w.q_wl), 1e-6);
    EXPECT_EQ(b[i].size_m, 1.0);
  }
  // The feature is the post's centre: the mission and the truth refer to L, not to a face.
  EXPECT_LT((s.landmark.p_w - s.landmarks[0].p_w).norm(), 1e-12);
  // A landmark list of single tags keeps the bundle off (each tag is its own landmark), and so
  // does the same post without `bundle: true`: its first tag is the target.
  EXPECT_FALSE(perceptionFor(sim::loadScenario("slalom_3_gates"), perception::PerceptionParams())
                   .bundleOn());
  sim::Scenario plain = s;
  plain.landmarks[0].bundle = false;
  plain.deriveFromMission();
  EXPECT_FALSE(perceptionFor(plain, perception::PerceptionParams()).bundleOn());
  EXPECT_LT((plain.landmark.p_w - s.landmarks[0].tagPose(0).p_w).norm(), 1e-12);
}

TEST(Mission, EstimatorIsGivenTheTargetTagsSize) {
  // The PnP rotation's noise scales with (d / s)²: the estimator must use the edge of the tag it
  // fuses, the course's 0.8 m tags, not its 1.0 m default.
  estimator::EstimatorParams base;
  base.tag_corner_sigma_rad = 3e-4;  // untouched
  const estimator::EstimatorParams e = estimatorFor(sim::loadScenario("slalom_3_gates"), base);
  EXPECT_EQ(e.tag_size_m, 0.8);
  EXPECT_EQ(e.tag_corner_sigma_rad, 3e-4);
  // The single landmark: form leaves the estimator's own size.
  EXPECT_EQ(params::toYaml(estimatorFor(sim::loadScenario("gate_reach_1"), base)),
            params::toYaml(base));
}

TEST(Mission, GateGoalIsWhereALevelCameraOnTheReferenceHeadingSeesSStarAtDStar) {
  for (double yaw_deg : {0.0, 20.0, -35.0}) {
    sim::Scenario s = sim::loadScenario("gate_reach_3");
    s.mission.gate_yaw_rad = yaw_deg * M_PI / 180.0;
    s.mission.s_star = Vec2(0.1, -0.05);
    const Mission m = missionFor(s);
    // Independent geometry: project the landmark into the camera of a body at the goal.
    const model::CameraMount mount;
    const model::Quat q_wb(Eigen::AngleAxisd(s.mission.gate_yaw_rad, Vec3::UnitZ()));
    const Vec3 p_c =
        (q_wb * mount.q_bc).conjugate() * (s.landmark.p_w - m.eval.goal_p_w - q_wb * mount.p_cb_b);
    EXPECT_NEAR(p_c.norm(), 2.0, 1e-9) << yaw_deg;
    EXPECT_LT((model::homogeneous(p_c) - s.mission.s_star).norm(), 1e-9) << yaw_deg;
    EXPECT_GE(m.scenario.duration_s, m.eval.converge_time_limit_s + 3.0);
  }
}

TEST(Mission, ParamsBuiltInCodeAreCheckedAgainstTheDeclaredRanges) {
  TrialConfig tc;
  tc.mission = loadMission("gate_reach_3");
  tc.stack.lockstep.step_us = 5;
  try {
    runTrial(tc);
    ADD_FAILURE() << "a 5 us scheduler step was accepted";
  } catch (const params::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("lockstep.step_us"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("[100, 10000]"), std::string::npos) << e.what();
  }
  tc.stack.lockstep.step_us = 1000;
  tc.stack.lockstep.latency.controller_latency = "guessed";
  EXPECT_THROW(runTrial(tc), params::ConfigError);
  // The written defaults load back to themselves.
  const StackParams d;
  EXPECT_EQ(params::toYaml(params::loadParamsFromString<StackParams>(params::toYaml(d))),
            params::toYaml(d));
}

TEST(Mission, FlyToolWritesTheScenarioAsFlownAndTheControllerMissionFromIt) {
  const std::string dir = std::string(PCVPC_BINARY_DIR) + "/tests/mission_config_out";
  std::filesystem::remove_all(dir);
  const std::string cmd = std::string(PCVPC_BINARY_DIR) +
                          "/bin/pcvpc_mission_config --scenario quarter_circle --speed 5 "
                          "--passes 2 --base " PCVPC_SOURCE_DIR "/config/controller.yaml --out " +
                          dir + "/controller.yaml --scenario-out " + dir +
                          "/scenario.yaml > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const sim::Scenario flown = sim::loadScenario(dir + "/scenario.yaml");
  const sim::Scenario expect = sim::loadScenario("quarter_circle").atSpeed(5.0, 2);
  EXPECT_EQ(flown.name, "quarter_circle");
  EXPECT_EQ(flown.mission.speed_mps, 5.0);
  EXPECT_EQ(flown.mission.passes, 2);
  EXPECT_EQ(flown.duration_s, expect.duration_s);
  EXPECT_EQ(flown.initial.p_w, expect.initial.p_w);
  const auto cp = params::loadParams<controller::ControllerParams>(dir + "/controller.yaml");
  EXPECT_EQ(params::toYaml(cp.mission), params::toYaml(expect.mission));
  // Everything else is the base file's.
  const auto base =
      params::loadParams<controller::ControllerParams>(PCVPC_SOURCE_DIR "/config/controller.yaml");
  EXPECT_EQ(params::toYaml(cp.ocp), params::toYaml(base.ocp));
  // An orbit goes all round the landmark: it is flown with the heading virtual camera (the
  // world-aligned one is undefined 90° from the landmark's normal), as pcvpc_experiment orbit.
  const std::string ocmd =
      std::string(PCVPC_BINARY_DIR) +
      "/bin/pcvpc_mission_config --scenario orbit_post --base " PCVPC_SOURCE_DIR
      "/config/controller.yaml --out " +
      dir + "/orbit_controller.yaml > /dev/null";
  ASSERT_EQ(std::system(ocmd.c_str()), 0) << ocmd;
  const auto op = params::loadParams<controller::ControllerParams>(dir + "/orbit_controller.yaml");
  EXPECT_TRUE(op.ocp.heading_virtual_camera);
  EXPECT_FALSE(base.ocp.heading_virtual_camera);
  EXPECT_EQ(op.mission.trajectory, "orbit");

  // The perception params of a flight: the base file's, with a landmark list's tags (and a
  // bundle's tag poses in L for a landmark measured as one: the orbit's post).
  for (const char* name : {"slalom_3_gates", "orbit_post", "gate_reach_1"}) {
    const std::string pcmd =
        std::string(PCVPC_BINARY_DIR) + "/bin/pcvpc_mission_config --scenario " + name +
        " --perception-base " PCVPC_SOURCE_DIR "/config/perception.yaml --perception-out " + dir +
        "/perception.yaml --out " + dir + "/c.yaml > /dev/null";
    ASSERT_EQ(std::system(pcmd.c_str()), 0) << pcmd;
    const auto written = params::loadParams<perception::PerceptionParams>(dir + "/perception.yaml");
    const auto pbase = params::loadParams<perception::PerceptionParams>(PCVPC_SOURCE_DIR
                                                                        "/config/perception.yaml");
    EXPECT_EQ(params::toYaml(written),
              params::toYaml(perceptionFor(sim::loadScenario(name), pbase)))
        << name;
  }
  EXPECT_EQ(params::loadParams<perception::PerceptionParams>(dir + "/perception.yaml").accepted_ids,
            std::vector<int>{0});  // gate_reach_1: the single form keeps the config's id

  // The estimator params of a flight: the base file's, with the target tag's size for a list.
  for (const auto& [name, size_m] : std::vector<std::pair<std::string, double>>{
           {"slalom_3_gates", 0.8}, {"gate_reach_1", 1.0}}) {
    const std::string ecmd =
        std::string(PCVPC_BINARY_DIR) + "/bin/pcvpc_mission_config --scenario " + name +
        " --estimator-base " PCVPC_SOURCE_DIR "/config/estimator.yaml --estimator-out " + dir +
        "/estimator.yaml --out " + dir + "/c.yaml > /dev/null";
    ASSERT_EQ(std::system(ecmd.c_str()), 0) << ecmd;
    EXPECT_EQ(params::loadParams<estimator::EstimatorParams>(dir + "/estimator.yaml").tag_size_m,
              size_m)
        << name;
  }

  // --schedule stamp (./pcvpc fly's) turns stamp_schedule on in both files and nothing else;
  // without it (arrival) the base files' value, off, stays.
  for (const std::string schedule : {"stamp", "arrival"}) {
    const std::string scmd =
        std::string(PCVPC_BINARY_DIR) +
        "/bin/pcvpc_mission_config --scenario quarter_circle --schedule " + schedule +
        " --base " PCVPC_SOURCE_DIR "/config/controller.yaml --out " + dir +
        "/sc.yaml --estimator-base " PCVPC_SOURCE_DIR "/config/estimator.yaml --estimator-out " +
        dir + "/se.yaml > /dev/null";
    ASSERT_EQ(std::system(scmd.c_str()), 0) << scmd;
    auto c = params::loadParams<controller::ControllerParams>(dir + "/sc.yaml");
    auto e = params::loadParams<estimator::EstimatorParams>(dir + "/se.yaml");
    EXPECT_EQ(c.stamp_schedule, schedule == "stamp");
    EXPECT_EQ(e.stamp_schedule, schedule == "stamp");
    EXPECT_FALSE(base.stamp_schedule);  // the lockstep experiments' rules stay the default
    c.stamp_schedule = base.stamp_schedule;
    c.mission = base.mission;
    EXPECT_EQ(params::toYaml(c), params::toYaml(base));
    e.stamp_schedule = false;
    EXPECT_EQ(params::toYaml(e), params::toYaml(params::loadParams<estimator::EstimatorParams>(
                                     PCVPC_SOURCE_DIR "/config/estimator.yaml")));
  }
  const std::string bad_schedule = std::string(PCVPC_BINARY_DIR) +
                                   "/bin/pcvpc_mission_config --scenario quarter_circle "
                                   "--schedule sometimes --out " +
                                   dir + "/x.yaml 2> /dev/null";
  EXPECT_EQ(WEXITSTATUS(std::system(bad_schedule.c_str())), 2);

  // A speed for a gate reach, or an unknown scenario, is a config error: exit 2.
  const std::string bad = std::string(PCVPC_BINARY_DIR) +
                          "/bin/pcvpc_mission_config --scenario gate_reach_1 --speed 5 --out " +
                          dir + "/x.yaml 2> /dev/null";
  EXPECT_EQ(WEXITSTATUS(std::system(bad.c_str())), 2);
  const std::string unknown = std::string(PCVPC_BINARY_DIR) +
                              "/bin/pcvpc_mission_config --scenario no_such --out " + dir +
                              "/x.yaml 2> /dev/null";
  EXPECT_EQ(WEXITSTATUS(std::system(unknown.c_str())), 2);
}

}  // namespace
}  // namespace pcvpc::runner
