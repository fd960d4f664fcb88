// Scenarios (built-ins vs the paper, YAML files, validation) and CONTROL handling (hold, rejection,
// timeout failsafe, status).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "pcvpc/model/trajectory.hpp"
#include "pcvpc/params/params.hpp"
#include "pcvpc/transport/channels.hpp"
#include "sim_test_util.hpp"

namespace pcvpc::sim {
namespace {

using transport::RecordingPublisher;

double yawDeg(const Quat& q) { return model::yawOf(q) * 180.0 / M_PI; }

std::string configErrorOf(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const params::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Scenario, GateReachingStartsAreThePapersTableI) {
  const double y[] = {6, 3, 0, -3, -6};
  const double yaw[] = {-30, -15, 0, 15, 30};
  for (int i = 0; i < 5; ++i) {
    const Scenario s = loadScenario("gate_reach_" + std::to_string(i + 1));
    EXPECT_EQ(s.name, "gate_reach_" + std::to_string(i + 1));
    EXPECT_LT((s.initial.p_w - Vec3(-2, y[i], 3)).norm(), 1e-12);
    EXPECT_NEAR(yawDeg(s.initial.q_wb), yaw[i], 1e-9);
    EXPECT_EQ(s.initial.v_w.norm(), 0.0);
    EXPECT_LT((s.landmark.p_w - Vec3(6, 0, 3)).norm(), 1e-12);
    EXPECT_EQ(s.mission.type, "gate_reach");
    EXPECT_EQ(s.mission.d_star_m, 2.0);
    EXPECT_EQ(s.mission.s_star, Vec2::Zero());
    EXPECT_EQ(s.mission.gate_yaw_rad, 0.0);
    EXPECT_EQ(s.duration_s, 20.0);
    EXPECT_EQ(s.seed, i + 1);
    // Each start faces the gate within 10°: the paper's headings point at the landmark.
    const Vec3 to = s.landmark.p_w - s.initial.p_w;
    EXPECT_NEAR(yaw[i], std::atan2(to.y(), to.x()) * 180.0 / M_PI, 10.0);
  }
  for (const char* bad : {"gate_reach_6", "nope"}) {
    const std::string e = configErrorOf([&] { loadScenario(bad); });
    EXPECT_NE(e.find(std::string("'") + bad + "'"), std::string::npos) << e;
    EXPECT_NE(e.find("known: "), std::string::npos) << e;
    EXPECT_NE(e.find("quarter_circle"), std::string::npos) << e;
  }
}

// Pass duration of the trapezoid on a path of length L: ramps over `ramp` of L each at constant
// acceleration (mean speed v/2), cruise in between at v.
double trapezoidPassS(double length_m, double v, double ramp) {
  return (2.0 * 2.0 * ramp * length_m + (1.0 - 2.0 * ramp) * length_m) / v;
}

TEST(Scenario, QuarterCircleStartsAtRestAtTheArcStartFacingTheLandmark) {
  const Scenario base = loadScenario("quarter_circle");
  EXPECT_EQ(base.mission.speed_mps, 8.0);  // ./pcvpc fly's default mission
  EXPECT_EQ(base.mission.passes, 1);
  for (double v : {1.0, 8.0, 10.0}) {
    const Scenario s = base.atSpeed(v, 3);
    // DESIGN §7: r = 8 m around the landmark (6, 0, 3), from 135°.
    const Vec3 expect = Vec3(6, 0, 3) + 8.0 * Vec3(std::cos(0.75 * M_PI), std::sin(0.75 * M_PI), 0);
    EXPECT_LT((s.initial.p_w - expect).norm(), 1e-9);
    EXPECT_NEAR(yawDeg(s.initial.q_wb), -45.0, 1e-9);  // towards (6, 0, 3)
    EXPECT_EQ(s.initial.v_w.norm(), 0.0);
    EXPECT_NEAR(s.duration_s,
                3.0 * trapezoidPassS(8.0 * M_PI / 2.0, v, 0.45) + Scenario::kArmingS + 2.0, 1e-9);
    EXPECT_EQ(s.mission.passes, 3);
    EXPECT_EQ(s.mission.speed_mps, v);
    ASSERT_NE(s.trajectory(), nullptr);
    // The end of the first pass is 225°, on the circle.
    const Vec3 end = s.trajectory()->sample(trapezoidPassS(8.0 * M_PI / 2.0, v, 0.45)).p_w;
    EXPECT_LT((end - (Vec3(6, 0, 3) + 8.0 * Vec3(std::cos(1.25 * M_PI), std::sin(1.25 * M_PI), 0)))
                  .norm(),
              1e-9);
  }
  EXPECT_THROW(loadScenario("gate_reach_1").atSpeed(8.0, 1), std::invalid_argument);
  EXPECT_THROW(base.atSpeed(0.0, 1), params::ConfigError);

  // The paper's fixed-heading circle: r = 4 m around (0, 0, 3), from (-4, 0, 3), heading 0.
  const Scenario c = loadScenario("circle_fixed_heading");
  EXPECT_LT((c.initial.p_w - Vec3(-4, 0, 3)).norm(), 1e-9);
  EXPECT_NEAR(yawDeg(c.initial.q_wb), 0.0, 1e-9);
  EXPECT_NEAR(c.duration_s, trapezoidPassS(2.0 * M_PI * 4.0, 2.0, 0.15) + Scenario::kArmingS + 2.0,
              1e-9);
  const auto traj = c.trajectory();
  for (double t = 0.0; t < traj->duration(); t += 0.37) {
    const model::TrajectorySample smp = traj->sample(t);
    EXPECT_NEAR((smp.p_w - Vec3(0, 0, 3)).norm(), 4.0, 1e-9);
    EXPECT_EQ(smp.yaw, 0.0);
  }
}

TEST(Scenario, TrajectoryKeysChangeThePathWithoutCode) {
  // A 5 m arc 1.5 m above the landmark, centred 1 m in front of it, 160° to 200°, two passes.
  const Scenario s = params::loadParamsFromString<Scenario>(
      "landmark: {p_w: [6, 0, 3]}\n"
      "initial: {at_path_start: true}\n"
      "mission: {type: trajectory, speed_mps: 3, passes: 2,\n"
      "          arc: {centre_l: [-1, 0], height_m: 1.5, radius_m: 5, phi_start_deg: 160,\n"
      "                phi_end_deg: 200}}\n",
      "arc.yaml");
  const Vec3 centre(5.0, 0.0, 4.5);
  const Vec3 start =
      centre + 5.0 * Vec3(std::cos(160.0 * M_PI / 180), std::sin(160.0 * M_PI / 180), 0);
  EXPECT_LT((s.initial.p_w - start).norm(), 1e-9);
  // Facing the landmark centre, not the arc centre.
  const Vec3 to = Vec3(6, 0, 3) - start;
  EXPECT_NEAR(model::yawOf(s.initial.q_wb), std::atan2(to.y(), to.x()), 1e-9);
  const double length = 5.0 * 40.0 * M_PI / 180.0;
  EXPECT_NEAR(s.duration_s, 2.0 * trapezoidPassS(length, 3.0, 0.45) + Scenario::kArmingS + 2.0,
              1e-9);
  EXPECT_TRUE(s.duration_from_mission);

  // Waypoints relative to the landmark.
  const Scenario w = params::loadParamsFromString<Scenario>(
      "landmark: {p_w: [1, 2, 3]}\n"
      "initial: {at_path_start: true}\n"
      "mission: {type: trajectory, trajectory: waypoints, speed_mps: 1,\n"
      "          waypoints_l: [-6, 0, 0, -4, 1, 0.5]}\n",
      "wp.yaml");
  EXPECT_LT((w.initial.p_w - Vec3(-5, 2, 3)).norm(), 1e-12);
  EXPECT_LT((w.trajectory()->sample(1e3).p_w - Vec3(-3, 3, 3.5)).norm(), 1e-9);

  // A start at the path needs a path; a derived start takes no explicit one.
  EXPECT_NE(configErrorOf([] {
              params::loadParamsFromString<Scenario>("initial: {at_path_start: true}\n", "g.yaml");
            }).find("initial.at_path_start"),
            std::string::npos);
  EXPECT_NE(configErrorOf([] {
              params::loadParamsFromString<Scenario>(
                  "initial: {at_path_start: true, p_w: [0, 0, 3]}\n"
                  "mission: {type: trajectory}\n",
                  "g.yaml");
            }).find("initial.p_w"),
            std::string::npos);
  EXPECT_NE(configErrorOf([] {
              params::loadParamsFromString<Scenario>(
                  "mission: {type: trajectory, arc: {radius_m: 0}}\n", "g.yaml");
            }).find("mission.arc.radius_m"),
            std::string::npos);

  // An orbit starts orbit_radius_m from the landmark at orbit_start_deg, orbit_height_m above
  // it, facing it; bad orbit keys name the key.
  const Scenario o = params::loadParamsFromString<Scenario>(
      "landmark: {p_w: [1, 2, 3]}\n"
      "initial: {at_path_start: true}\n"
      "mission: {type: trajectory, trajectory: orbit, orbit_radius_m: 4, orbit_start_deg: 90}\n",
      "orbit.yaml");
  EXPECT_LT((o.initial.p_w - Vec3(1, 6, 4.5)).norm(), 1e-12);
  EXPECT_NEAR(yawDeg(o.initial.q_wb), -90.0, 1e-9);
  for (const std::string bad : {"orbit_turns: 0", "orbit_radius_m: 0", "orbit_height_m: .nan",
                                "orbit_direction: sideways"}) {
    const std::string key = "mission." + bad.substr(0, bad.find(':'));
    EXPECT_NE(configErrorOf([&] {
                params::loadParamsFromString<Scenario>(
                    "mission: {type: trajectory, trajectory: orbit, " + bad + "}\n", "g.yaml");
              }).find(key),
              std::string::npos)
        << bad;
  }
}

TEST(Scenario, EveryShippedFileLoads) {
  int n = 0;
  for (const std::string& name : scenarioNames()) {
    EXPECT_NO_THROW(loadScenario(name)) << name;
    ++n;
  }
  EXPECT_GE(n, 8);  // the Table I starts, quarter circle, fixed-heading circle, examples
  const std::string dir = std::string(PCVPC_SOURCE_DIR) + "/config/scenarios";
  EXPECT_EQ(scenarioDirectory(), dir);
  // A path and a name give the same scenario.
  const Scenario a = loadScenario(dir + "/gate_reach_1.yaml");
  const Scenario b = loadScenario("gate_reach_1");
  EXPECT_EQ(a.initial.p_w, b.initial.p_w);
  EXPECT_EQ(a.name, b.name);
  const Scenario q = loadScenario("quarter_circle_8mps");
  const Scenario qb = loadScenario("quarter_circle").atSpeed(8.0, 3);
  EXPECT_LT((q.initial.p_w - qb.initial.p_w).norm(), 1e-12);
  EXPECT_NEAR(yawDeg(q.initial.q_wb), yawDeg(qb.initial.q_wb), 1e-12);
  EXPECT_EQ(q.duration_s, qb.duration_s);
  EXPECT_EQ(q.mission.passes, 3);
  const Scenario f = loadScenario("gate_reach_3_faults");
  EXPECT_EQ(f.faults.occlusions.size(), 2u);
  EXPECT_EQ(f.faults.dropouts.size(), 1u);
  EXPECT_EQ(f.faults.occlusions[1].mode, "blank");
}

TEST(Scenario, EveryShippedFileBuildsASimulatorThatRendersItsScene) {
  // What pcvpc_sim does with a scenario: build the simulator (its scene, every tag id checked
  // against the family) and render a frame with the tag perception targets projected in front.
  for (const std::string& name : scenarioNames()) {
    const Scenario s = loadScenario(name);
    Simulator sim(test::quietParams(), s, test::kStart);
    const std::size_t objects = s.landmarks.empty() ? 1u : [&] {
      std::size_t n = 0;
      for (const Landmark& l : s.landmarks) n += (l.has_gate ? 1u : 0u) + l.tags.size();
      return n;
    }();
    EXPECT_EQ(sim.scene().size(), objects) << name;
    Vec3 p_wc;
    Quat q_wc;
    cameraPoseFromBody(s.initial.p_w, s.initial.q_wb, SimParams().camera_mount, &p_wc, &q_wc);
    const image_t img = sim.renderer().render(p_wc, q_wc, sim.scene());
    EXPECT_EQ(img.size, 640 * 480) << name;
  }
}

TEST(Scenario, LandmarkListPlacesEachTagInTheWorldAndTargetsTheFirstInOrder) {
  const Scenario s = loadScenario("slalom_3_gates");
  ASSERT_EQ(s.landmarks.size(), 3u);
  EXPECT_EQ(s.landmark_order, (std::vector<std::string>{"gate_1", "gate_2", "gate_3"}));
  for (const Landmark& l : s.landmarks) {
    ASSERT_TRUE(l.has_gate);
    EXPECT_EQ(l.gate.inner_m, 1.5);
    EXPECT_EQ(l.gate.outer_m, 1.9);
    ASSERT_EQ(l.tags.size(), 1u);
    EXPECT_EQ(l.tags[0].size_m, 0.8);
    // An upright gate: y_L = -z_W, so the tag 1.55 m "above" (-y_L) is 1.55 m higher in W, and
    // the gate normal z_L is horizontal, yawed ±30° from +x_W.
    const LandmarkPose tag = l.tagPose(0);
    EXPECT_LT((tag.p_w - (l.p_w + Vec3(0, 0, 1.55))).norm(), 1e-5) << l.name;
    const Vec3 z_l = l.q_wl * Vec3::UnitZ();
    EXPECT_NEAR(z_l.z(), 0.0, 1e-5);
    EXPECT_NEAR(std::abs(std::atan2(z_l.y(), z_l.x())) * 180.0 / M_PI, 30.0, 1e-3) << l.name;
  }
  EXPECT_NEAR(s.landmarks[1].p_w.z() - s.landmarks[0].p_w.z(), 1.0, 1e-12);
  EXPECT_NEAR((s.landmarks[1].p_w - s.landmarks[0].p_w).norm(), 8.0, 0.5);
  // The landmark flown to is the first tag of the first landmark in order; perception's tag list
  // puts it first.
  EXPECT_LT((s.landmark.p_w - s.landmarks[0].tagPose(0).p_w).norm(), 1e-12);
  const auto tags = s.tagList();
  ASSERT_EQ(tags.size(), 3u);
  EXPECT_EQ(tags[0], std::make_pair(1, 0.8));
  EXPECT_EQ(tags[2].first, 3);

  // A single-landmark file has no list.
  const Scenario single = loadScenario("gate_reach_1");
  EXPECT_TRUE(single.landmarks.empty());
  EXPECT_TRUE(single.landmark_order.empty());
  EXPECT_TRUE(single.tagList().empty());
}

TEST(Scenario, LandmarkOrderChoosesTheTarget) {
  const std::string yaml =
      "landmarks:\n"
      "  - {name: a, p_w: [6, 0, 3], tags: [{id: 4, size_m: 0.5}]}\n"
      "  - name: b\n"
      "    p_w: [10, 2, 3]\n"
      "    q_wl: [0.5, -0.5, 0.5, -0.5]\n"
      "    tags: [{id: 7, size_m: 0.8, p_l: [0.5, -1, 0]}, {id: 9, size_m: 0.3}]\n"
      "mission: {landmark_order: [b, a, b], type: gate_reach}\n";
  const Scenario s = params::loadParamsFromString<Scenario>(yaml, "s.yaml");
  EXPECT_EQ(s.landmark_order, (std::vector<std::string>{"b", "a", "b"}));
  EXPECT_FALSE(s.landmarks[0].has_gate);
  // Tag 7 of b: p_l = (0.5, -1, 0) in L = (0, -0.5, +1) in W for the upright landmark.
  EXPECT_LT((s.landmark.p_w - Vec3(10.0, 1.5, 4.0)).norm(), 1e-12);
  const auto tags = s.tagList();
  ASSERT_EQ(tags.size(), 3u);
  EXPECT_EQ(tags[0].first, 7);
  EXPECT_EQ(tags[1].first, 4);
  EXPECT_EQ(tags[2].first, 9);
  // The same landmark b as a bundle: the landmark flown to is b's frame L, not its first tag.
  const Scenario bundle = params::loadParamsFromString<Scenario>(
      yaml.substr(0, yaml.find("mission:")) + "    bundle: true\n" +
          yaml.substr(yaml.find("mission:")),
      "s.yaml");
  EXPECT_TRUE(bundle.landmarks[1].isBundle());
  EXPECT_LT((bundle.landmark.p_w - Vec3(10.0, 2.0, 3.0)).norm(), 1e-12);
  const std::string one_tag =
      "landmarks:\n  - {name: a, p_w: [6, 0, 3], bundle: true, tags: [{id: 4, size_m: 0.5}]}\n"
      "mission: {type: gate_reach}\n";
  EXPECT_THROW(params::loadParamsFromString<Scenario>(one_tag, "s.yaml"), params::ConfigError);
}

TEST(Scenario, InvalidLandmarkListsNameTheKeyAndTheRange) {
  const auto error = [](const std::string& y) {
    return configErrorOf([y] { params::loadParamsFromString<Scenario>(y, "s.yaml"); });
  };
  const std::string tag = "tags: [{id: 1, size_m: 0.8}]";
  const auto expectError = [&](const std::string& yaml, const std::vector<std::string>& parts) {
    const std::string e = error(yaml);
    EXPECT_NE(e.find("s.yaml"), std::string::npos) << yaml << " -> " << e;
    for (const std::string& part : parts)
      EXPECT_NE(e.find(part), std::string::npos) << yaml << " -> " << e << " (want " << part << ")";
  };
  expectError("landmark: {p_w: [6, 0, 3]}\nlandmarks: [{name: a, " + tag + "}]\n",
              {"landmarks", "not both"});
  expectError("landmarks: [{" + tag + "}]\n", {"landmarks[0].name", "required"});
  expectError("landmarks: [{name: '', " + tag + "}]\n", {"landmarks[0].name"});
  expectError("landmarks: [{name: a}]\n", {"landmarks[0].tags", "required"});
  expectError("landmarks: [{name: a, tags: []}]\n", {"landmarks[0].tags", "1..64"});
  expectError("landmarks: [{name: a, tags: [{size_m: 0.8}]}]\n",
              {"landmarks[0].tags[0].id", "required"});
  expectError("landmarks: [{name: a, tags: [{id: 1}]}]\n",
              {"landmarks[0].tags[0].size_m", "required"});
  expectError("landmarks: [{name: a, tags: [{id: -2, size_m: 0.8}]}]\n",
              {"landmarks[0].tags[0].id", "[0, 1000000]"});
  expectError("landmarks: [{name: a, tags: [{id: 1, size_m: 0}]}]\n",
              {"landmarks[0].tags[0].size_m", "[0.01, 100]"});
  expectError("landmarks: [{name: a, tags: [{id: 1, size_m: 0.8, p_l: [0, 200, 0]}]}]\n",
              {"landmarks[0].tags[0].p_l", "[-100, 100]"});
  expectError("landmarks: [{name: a, tags: [{id: 1, size_m: 0.8, q_lt: [1, 1, 0, 0]}]}]\n",
              {"landmarks[0].tags[0].q_lt", "unit norm"});
  expectError("landmarks: [{name: a, tags: [{id: 1, size_m: 0.8, colour: red}]}]\n",
              {"landmarks[0].tags[0].colour"});
  expectError("landmarks: [{name: a, p_w: [6, 0, .nan], " + tag + "}]\n",
              {"landmarks[0].p_w", "not finite"});
  expectError("landmarks: [{name: a, gate: {inner_m: 2, outer_m: 1.5}, " + tag + "}]\n",
              {"landmarks[0].gate.outer_m", "larger than inner_m"});
  expectError("landmarks: [{name: a, gate: {outer_m: 1.5}, " + tag + "}]\n",
              {"landmarks[0].gate.inner_m", "required"});
  expectError("landmarks: [{name: a, gate: {inner_m: 0.001, outer_m: 1.5}, " + tag + "}]\n",
              {"landmarks[0].gate.inner_m", "[0.01, 100]"});
  expectError("landmarks: [{name: a, " + tag + "}, {name: a, tags: [{id: 2, size_m: 1}]}]\n",
              {"landmarks[1].name", "two landmarks"});
  expectError("landmarks: [{name: a, " + tag + "}, {name: b, " + tag + "}]\n",
              {"landmarks[1].tags[0].id", "used twice"});
  expectError("landmarks: [{name: a, tags: [{id: 3, size_m: 1}, {id: 3, size_m: 1}]}]\n",
              {"landmarks[0].tags[1].id", "used twice"});
  expectError("landmarks: [{name: a, " + tag + "}]\nmission: {landmark_order: [a, c]}\n",
              {"mission.landmark_order[1]", "'c' not one of {a}"});
  expectError("landmarks: [{name: a, " + tag + "}]\nmission: {landmark_order: []}\n",
              {"mission.landmark_order", "1..1000"});
  expectError("mission: {landmark_order: [a]}\n", {"mission.landmark_order", "landmarks"});
}

TEST(Scenario, TagIdsOutsideTheRenderedFamilyFailWhenTheSimulatorIsBuilt) {
  // tag36h11 has 587 codes: the scenario's range allows any id, the sim's family decides.
  const Scenario s = params::loadParamsFromString<Scenario>(
      "landmarks: [{name: a, tags: [{id: 600, size_m: 0.8}]}]\n", "s.yaml");
  EXPECT_THROW(Simulator(test::quietParams(), s, test::kStart), std::invalid_argument);
}

TEST(Scenario, CommandLineOverridesRederiveTheFlight) {
  const Scenario q = withOverrides(loadScenario("quarter_circle"), 4.0, 2, 0.0);
  EXPECT_EQ(q.mission.speed_mps, 4.0);
  EXPECT_EQ(q.mission.passes, 2);
  EXPECT_NEAR(q.duration_s, 2.0 * trapezoidPassS(4.0 * M_PI, 4.0, 0.45) + Scenario::kArmingS + 2.0,
              1e-9);
  EXPECT_EQ(withOverrides(q, 0.0, 0, 7.5).duration_s, 7.5);
  EXPECT_EQ(withOverrides(q, 0.0, 0, 0.0).duration_s, q.duration_s);
  const std::string e =
      configErrorOf([] { withOverrides(loadScenario("gate_reach_2"), 8.0, 0, 0); });
  EXPECT_NE(e.find("--speed"), std::string::npos) << e;
}

TEST(Scenario, ConfigSimYamlHoldsTheDefaults) {
  const SimParams f =
      params::loadParams<SimParams>(std::string(PCVPC_SOURCE_DIR) + "/config/sim.yaml");
  const SimParams d;
  EXPECT_EQ(f.physics_hz, d.physics_hz);
  EXPECT_EQ(f.vehicle.mass_kg, d.vehicle.mass_kg);
  EXPECT_EQ(f.vehicle.inertia_kg_m2, d.vehicle.inertia_kg_m2);
  EXPECT_EQ(f.motors.tau_down_s, d.motors.tau_down_s);
  EXPECT_EQ(f.rate_control.p_1_s, d.rate_control.p_1_s);
  EXPECT_EQ(f.sensors.gyro_noise_density_rad_s_sqrt_hz, d.sensors.gyro_noise_density_rad_s_sqrt_hz);
  EXPECT_EQ(f.sensors.accel_random_walk_m_s3_sqrt_hz, d.sensors.accel_random_walk_m_s3_sqrt_hz);
  EXPECT_EQ(f.camera.fx_px, d.camera.fx_px);
  EXPECT_EQ(f.camera_mount.p_cb_b, d.camera_mount.p_cb_b);
  EXPECT_EQ(f.render.gate_bar_m, d.render.gate_bar_m);
  EXPECT_EQ(f.command.timeout_s, d.command.timeout_s);
}

TEST(Scenario, InvalidFilesNameTheKeyAndTheRange) {
  auto scen = [](const std::string& y) {
    return [y] { params::loadParamsFromString<Scenario>(y, "s.yaml"); };
  };
  std::string e = configErrorOf(scen("bounds: {min_altitude_m: -1}\n"));
  EXPECT_NE(e.find("bounds.min_altitude_m"), std::string::npos) << e;
  EXPECT_NE(e.find("s.yaml"), std::string::npos) << e;
  EXPECT_NE(configErrorOf(scen("initial: {yaw_deg: 10, q_wb: [1, 0, 0, 0]}\n")).find("yaw_deg"),
            std::string::npos);
  EXPECT_NE(configErrorOf(scen("faults: {dropouts: [{stream: lidar, t0_s: 1, t1_s: 2}]}\n"))
                .find("stream"),
            std::string::npos);
  EXPECT_NE(configErrorOf(scen("faults: {occlusions: [{t0_s: 3, t1_s: 2}]}\n")).find("t1_s"),
            std::string::npos);
  EXPECT_NE(configErrorOf(scen("duration_s: .nan\n")).find("duration_s"), std::string::npos);
  EXPECT_NE(configErrorOf(scen("unknown_key: 1\n")).find("unknown_key"), std::string::npos);
  auto par = [](const std::string& y) {
    return [y] { params::loadParamsFromString<SimParams>(y, "p.yaml"); };
  };
  EXPECT_NE(configErrorOf(par("physics_hz: 3000\n")).find("physics_hz"), std::string::npos);
  EXPECT_NE(configErrorOf(par("physics_hz: 100\n")).find("physics_hz"), std::string::npos);
  EXPECT_NE(configErrorOf(par("motors: {tau_up_s: 0}\n")).find("motors.tau_up_s"),
            std::string::npos);
  EXPECT_NE(configErrorOf(par("sensors: {truth_hz: 50}\n")).find("sensors.truth_hz"),
            std::string::npos);
  EXPECT_NE(configErrorOf(par("motors: {max_thrust_n: 3}\n")).find("max_thrust_n"),
            std::string::npos);
  EXPECT_THROW(loadScenario("/nonexistent/scenario.yaml"), params::ConfigError);
}

// ------------------------------------------------------------------ commands

TEST(Commands, LastValidCommandIsHeldBetweenMessages) {
  Simulator sim(test::quietParams(), test::hoverScenario(), test::kStart);
  sim.setCameraEnabled(false);
  RecordingPublisher out;
  ASSERT_TRUE(sim.applyControl(test::command(test::kStart, 9.81, Vec3(0.5, 0, 0)), test::kStart));
  sim.advanceTo(test::kStart + 190000, out);  // 0.19 s, below the 0.2 s timeout
  EXPECT_EQ(sim.commandMode(), Simulator::CommandMode::kCommand);
  EXPECT_NEAR(sim.state().omega_b.x(), 0.5, 0.03);
  sim.advanceTo(test::kStart + 210000, out);  // past the timeout: failsafe
  EXPECT_EQ(sim.commandMode(), Simulator::CommandMode::kFailsafe);
}

TEST(Commands, BadCommandsAreRejectedCountedAndTheLastValidOneKept) {
  const SimParams p = test::quietParams();
  Simulator sim(p, test::hoverScenario(), test::kStart);
  sim.setCameraEnabled(false);
  RecordingPublisher out;
  const std::int64_t t0 = test::kStart;
  ASSERT_TRUE(sim.applyControl(test::command(t0 + 10, 9.81, Vec3(0.2, 0, 0)), t0));
  const std::uint8_t garbage[] = {1, 2, 3, 4, 5, 6, 7};
  EXPECT_FALSE(sim.receiveControl(garbage, sizeof(garbage), t0));
  EXPECT_FALSE(sim.receiveControl(nullptr, 0, t0));
  // Encoded but with a NaN thrust / out-of-range values / bad mode / stale utime.
  std::vector<control_cmd_t> bad = {
      test::command(t0 + 20, NAN, Vec3::Zero()),     test::command(t0 + 30, 99.0, Vec3::Zero()),
      test::command(t0 + 40, -1.0, Vec3::Zero()),    test::command(t0 + 50, 9.81, Vec3(0, 40.0, 0)),
      test::command(t0 + 60, 9.81, Vec3::Zero(), 7), test::command(t0 + 5, 9.81, Vec3::Zero())};
  bad[0].omega_b[2] = INFINITY;
  for (const auto& c : bad) {
    std::vector<std::uint8_t> buf(c.getEncodedSize());
    c.encode(buf.data(), 0, static_cast<int>(buf.size()));
    EXPECT_FALSE(sim.receiveControl(buf.data(), static_cast<int>(buf.size()), t0));
  }
  // Truncated valid payload.
  const control_cmd_t ok = test::command(t0 + 70, 9.81, Vec3::Zero());
  std::vector<std::uint8_t> buf(ok.getEncodedSize());
  ok.encode(buf.data(), 0, static_cast<int>(buf.size()));
  EXPECT_FALSE(sim.receiveControl(buf.data(), static_cast<int>(buf.size()) - 3, t0));
  EXPECT_EQ(sim.status().commands_rejected, 9);
  EXPECT_EQ(sim.counters().dropped_decode, 3);
  EXPECT_EQ(sim.counters().dropped_nonfinite, 1);
  EXPECT_EQ(sim.counters().dropped_invalid, 4);
  EXPECT_EQ(sim.counters().dropped_order, 1);
  EXPECT_EQ(sim.counters().received, 1);
  sim.advanceTo(t0 + 100000, out);
  EXPECT_NEAR(sim.state().omega_b.x(), 0.2, 0.02);  // still the valid command
  const auto health = test::decodeAll<node_health_t>(out, transport::kNodeHealth);
  EXPECT_TRUE(health.empty());  // 1 Hz: none yet
  sim.advanceTo(t0 + 1000000, out);
  const auto h = test::decodeAll<node_health_t>(out, transport::kNodeHealth);
  ASSERT_EQ(h.size(), 1u);
  EXPECT_EQ(h[0].node, "sim");
  EXPECT_EQ(h[0].dropped_invalid, 4);
}

TEST(Commands, TimeoutWithoutVelocityLevelsHoversThenDescendsAndLands) {
  Scenario sc = test::hoverScenario(12.0);
  sc.initial.p_w.z() = 2.0;
  sc.bounds.min_altitude_m = 0.0;
  SimParams p = test::quietParams();
  p.autopilot.velocity_sensor_to_autopilot = false;  // no velocity source: the level law
  Simulator sim(p, sc, test::kStart);
  sim.setCameraEnabled(false);
  RecordingPublisher out;
  std::int64_t cmd_t = test::kStart;
  // 0.5 s of commands rolling the vehicle and climbing, then silence.
  test::run(sim, 0.5, out, [&](std::int64_t now) {
    if ((now - test::kStart) % 50000 == 0)
      sim.applyControl(test::command(cmd_t += 50000, 10.5, Vec3(0.3, 0, 0)), now);
  });
  EXPECT_EQ(sim.commandMode(), Simulator::CommandMode::kCommand);
  test::run(sim, 0.3, out);
  EXPECT_EQ(sim.commandMode(), Simulator::CommandMode::kFailsafe);
  test::run(sim, 1.2, out);  // ~1.5 s into the failsafe hover: level, no vertical speed
  const double tilt = std::acos((sim.state().q_wb * Vec3::UnitZ()).z());
  EXPECT_LT(tilt, 0.02);
  EXPECT_LT(std::fabs(sim.state().v_w.z()), 0.05);
  test::run(sim, 1.5, out);  // descending at the configured speed
  EXPECT_NEAR(sim.state().v_w.z(), -p.command.failsafe_descent_mps, 0.05);
  test::run(sim, 6.0, out);  // lands softly and rests
  EXPECT_TRUE(sim.state().on_ground);
  ASSERT_TRUE(sim.lastTouchdown().has_value());
  EXPECT_NEAR(sim.lastTouchdown()->speed_mps, p.command.failsafe_descent_mps, 0.1);
  EXPECT_EQ(sim.failsafeCause(), Simulator::FailsafeCause::kTimeout);
  EXPECT_EQ(sim.failsafeLaw(), Simulator::FailsafeLaw::kLevel);
  EXPECT_EQ(sim.health().failsafe_law, +node_health_t::LAW_LEVEL);
  EXPECT_EQ(sim.status().state, +sim_status_t::STATE_RUNNING);
  // A valid command resumes command following.
  EXPECT_TRUE(sim.applyControl(test::command(cmd_t += 50000, 12.0, Vec3::Zero()), sim.nowUtime()));
  EXPECT_EQ(sim.commandMode(), Simulator::CommandMode::kCommand);
}

double tiltDeg(const VehicleState& s) { return model::tiltDeg(s.q_wb); }

TEST(Commands, FailsafeCommandLevelsFromABankAndLandsSoftlyIgnoringItsRates) {
  Scenario sc = test::hoverScenario(20.0);
  sc.initial.p_w.z() = 3.0;
  sc.bounds.min_altitude_m = 0.0;
  SimParams p = test::quietParams();
  p.autopilot.velocity_sensor_to_autopilot = false;  // no velocity source: the level law
  Simulator sim(p, sc, test::kStart);
  sim.setCameraEnabled(false);
  RecordingPublisher out;
  std::int64_t cmd_t = test::kStart;
  // Bank to the right at 1 rad/s for 0.5 s, then hold the bank with the vertical thrust kept.
  test::run(sim, 0.5, out, [&](std::int64_t now) {
    if ((now - test::kStart) % 50000 == 0)
      sim.applyControl(test::command(cmd_t += 50000, 10.5, Vec3(1.0, 0, 0)), now);
  });
  const double bank_deg = tiltDeg(sim.state());
  const double entry_roll_rate = sim.state().omega_b.x();
  ASSERT_GT(bank_deg, 20.0);
  ASSERT_EQ(sim.commandMode(), Simulator::CommandMode::kCommand);

  // From now on FAILSAFE at 20 Hz whose thrust and rates would roll further and climb hard: the
  // autopilot must ignore them and fly its own law on its own attitude estimate.
  const std::int64_t entry = sim.nowUtime();
  double max_tilt = 0.0, level_after_s = -1.0, last_vz = 0.0;
  double vz_in_hover = 0.0, vz_descending = 0.0;
  test::run(sim, 12.0, out, [&](std::int64_t now) {
    if ((now - test::kStart) % 50000 == 0) {
      ASSERT_TRUE(sim.applyControl(
          test::command(cmd_t += 50000, 16.0, Vec3(2.0, 0, 0), control_cmd_t::MODE_FAILSAFE), now));
    }
    const VehicleState& s = sim.state();
    const double t = 1e-6 * static_cast<double>(now - entry);
    const double tilt = tiltDeg(s);
    max_tilt = std::max(max_tilt, tilt);
    if (level_after_s < 0.0 && tilt < 2.0) level_after_s = t;
    if (std::fabs(t - 1.5) < 1e-6) vz_in_hover = s.v_w.z();
    if (std::fabs(t - (p.command.failsafe_hover_s + 1.5)) < 1e-6) vz_descending = s.v_w.z();
    if (!s.on_ground) last_vz = s.v_w.z();
  });
  EXPECT_EQ(sim.commandMode(), Simulator::CommandMode::kFailsafe);
  EXPECT_EQ(sim.failsafeCause(), Simulator::FailsafeCause::kCommanded);
  EXPECT_EQ(sim.failsafeEntries(), 1);  // 240 FAILSAFE commands, one failsafe (timer kept)
  std::printf(
      "failsafe from a %.1f deg bank (rolling at %.2f rad/s): max tilt %.1f deg, level "
      "(< 2 deg) after %.2f s, touchdown at %.3f m/s, tilt %.2f deg\n",
      bank_deg, entry_roll_rate, max_tilt, level_after_s,
      sim.lastTouchdown() ? sim.lastTouchdown()->speed_mps : -1.0,
      sim.lastTouchdown() ? sim.lastTouchdown()->tilt_deg : -1.0);
  // Levels within 0.6 s (the roll rate it had stops within a few degrees), holds altitude, then
  // descends at the set speed.
  EXPECT_LE(max_tilt, bank_deg + 3.0);
  EXPECT_GE(level_after_s, 0.0);
  EXPECT_LT(level_after_s, 0.6);
  EXPECT_LT(std::fabs(vz_in_hover), 0.1);
  EXPECT_NEAR(vz_descending, -p.command.failsafe_descent_mps, 0.05);
  // Lands level and softly; the touchdown record agrees with the true state just before contact.
  ASSERT_TRUE(sim.state().on_ground);
  ASSERT_TRUE(sim.lastTouchdown().has_value());
  const Simulator::Touchdown& td = *sim.lastTouchdown();
  EXPECT_FALSE(td.crash);
  EXPECT_LE(td.speed_mps, p.vehicle.max_touchdown_speed_mps);
  EXPECT_NEAR(td.speed_mps, -last_vz, 0.02);
  EXPECT_NEAR(td.speed_mps, p.command.failsafe_descent_mps, 0.1);
  EXPECT_LT(td.tilt_deg, 2.0);
  EXPECT_EQ(sim.status().state, +sim_status_t::STATE_RUNNING);
  const auto health = test::decodeAll<node_health_t>(out, transport::kNodeHealth);
  ASSERT_FALSE(health.empty());
  EXPECT_EQ(health.back().failsafe_entries, 1);
  EXPECT_EQ(health.back().failsafe_exits, 0);
  EXPECT_EQ(health.back().failsafe_cause, +node_health_t::FAILSAFE_COMMANDED);

  // A valid MPC command resumes command following; the exit is counted.
  EXPECT_TRUE(sim.applyControl(test::command(cmd_t += 50000, 12.0, Vec3::Zero()), sim.nowUtime()));
  EXPECT_EQ(sim.commandMode(), Simulator::CommandMode::kCommand);
  EXPECT_EQ(sim.failsafeExits(), 1);
  EXPECT_EQ(sim.health().failsafe_exits, 1);
}

TEST(Commands, FailsafeAndIdleContentIsAdvisoryAndIdleHoldsHover) {
  Simulator sim(test::quietParams(), test::hoverScenario(), test::kStart);
  sim.setCameraEnabled(false);
  RecordingPublisher out;
  std::int64_t t = test::kStart;
  auto send = [&](double thrust, const Vec3& omega, std::int8_t mode) {
    t += 1000;
    return sim.applyControl(test::command(t, thrust, omega, mode), t);
  };
  // Thrust and rates out of the accepted range do not reject a FAILSAFE (or IDLE) command: only
  // the mode is read. The same content in MODE_MPC is rejected.
  EXPECT_FALSE(send(99.0, Vec3(0, 40.0, 0), control_cmd_t::MODE_MPC));
  EXPECT_TRUE(send(99.0, Vec3(0, 40.0, 0), control_cmd_t::MODE_FAILSAFE));
  EXPECT_EQ(sim.commandMode(), Simulator::CommandMode::kFailsafe);
  EXPECT_EQ(sim.health().failsafe_cause, +node_health_t::FAILSAFE_COMMANDED);
  EXPECT_TRUE(send(-5.0, Vec3(40.0, 0, 0), control_cmd_t::MODE_IDLE));
  EXPECT_EQ(sim.commandMode(), Simulator::CommandMode::kHoverHold);
  EXPECT_EQ(sim.failsafeExits(), 1);
  // IDLE keeps the link alive and holds hover: no timeout failsafe, level, no vertical speed.
  test::run(sim, 3.0, out, [&](std::int64_t now) {
    if ((now - test::kStart) % 50000 == 0)
      sim.applyControl(test::command(t += 50000, 0.0, Vec3::Zero(), control_cmd_t::MODE_IDLE), now);
  });
  EXPECT_EQ(sim.commandMode(), Simulator::CommandMode::kHoverHold);
  EXPECT_EQ(sim.failsafeEntries(), 1);
  EXPECT_LT(tiltDeg(sim.state()), 0.5);
  EXPECT_LT(std::fabs(sim.state().v_w.z()), 0.02);
  // A timeout failsafe is reported as such.
  test::run(sim, 0.5, out);
  EXPECT_EQ(sim.failsafeCause(), Simulator::FailsafeCause::kTimeout);
  EXPECT_EQ(sim.health().failsafe_cause, +node_health_t::FAILSAFE_CONTROL_TIMEOUT);
  EXPECT_EQ(sim.failsafeEntries(), 2);
}

TEST(Commands, VelocityHoldThrustAndRatesAreFollowedWithTheMpcRangeChecks) {
  const SimParams p = test::quietParams();
  Simulator sim(p, test::hoverScenario(), test::kStart);
  sim.setCameraEnabled(false);
  RecordingPublisher out;
  std::int64_t t = test::kStart;
  auto hold = [&](double thrust, const Vec3& omega, std::int8_t phase) {
    t += 1000;
    return sim.applyControl(
        test::command(t, thrust, omega, control_cmd_t::MODE_VELOCITY_HOLD, phase), t);
  };
  // The controller's braking failsafe is followed like MODE_MPC, with the same range checks.
  EXPECT_FALSE(hold(99.0, Vec3::Zero(), control_cmd_t::PHASE_BRAKE));
  EXPECT_FALSE(hold(9.81, Vec3(0, 40.0, 0), control_cmd_t::PHASE_BRAKE));
  EXPECT_FALSE(hold(9.81, Vec3::Zero(), 5));  // no such phase
  EXPECT_EQ(sim.counters().dropped_invalid, 3);
  ASSERT_TRUE(hold(9.81, Vec3(0.4, 0, 0), control_cmd_t::PHASE_BRAKE));
  EXPECT_EQ(sim.commandMode(), Simulator::CommandMode::kCommand);
  EXPECT_EQ(sim.failsafeEntries(), 0);  // the controller flies it: no autopilot failsafe
  sim.advanceTo(t + 150000, out);
  EXPECT_NEAR(sim.state().omega_b.x(), 0.4, 0.03);  // the commanded roll rate is flown
}

TEST(Commands, VelocityHoldLandedFollowsThrustDownToIdleBelowThrustMin) {
  SimParams p = test::quietParams();
  p.command.thrust_min_mps2 = 2.0;
  Scenario sc = test::hoverScenario(10.0);
  sc.initial.p_w.z() = p.vehicle.ground_clearance_m;  // resting on the ground
  sc.bounds.min_altitude_m = 0.0;
  Simulator sim(p, sc, test::kStart);
  sim.setCameraEnabled(false);
  RecordingPublisher out;
  std::int64_t t = test::kStart;
  auto send = [&](double thrust, std::int8_t mode, std::int8_t phase) {
    t += 1000;
    return sim.applyControl(test::command(t, thrust, Vec3::Zero(), mode, phase), t);
  };
  // Below thrust_min_mps2 only a landed VELOCITY_HOLD is followed: the rotors go to idle.
  EXPECT_FALSE(send(0.0, control_cmd_t::MODE_MPC, control_cmd_t::PHASE_NONE));
  EXPECT_FALSE(send(0.0, control_cmd_t::MODE_VELOCITY_HOLD, control_cmd_t::PHASE_DESCEND));
  ASSERT_TRUE(send(0.0, control_cmd_t::MODE_VELOCITY_HOLD, control_cmd_t::PHASE_LANDED));
  test::run(sim, 0.15, out);  // ~6 spin-down time constants
  EXPECT_FALSE(sim.done());
  EXPECT_TRUE(sim.state().on_ground);
  for (int i = 0; i < 4; ++i) EXPECT_LT(sim.state().thrust_n[i], 0.05 * p.motors.max_thrust_n);
}

TEST(Status, FinishesAfterTheDurationAndFailsBelowMinimumAltitude) {
  {
    Simulator sim(test::quietParams(), test::hoverScenario(2.0), test::kStart);
    sim.setCameraEnabled(false);
    RecordingPublisher out;
    test::run(sim, 3.0, out, nullptr, 10000);
    EXPECT_TRUE(sim.done());
    const auto st = sim.status();
    EXPECT_EQ(st.state, +sim_status_t::STATE_FINISHED);
    EXPECT_EQ(st.progress, 1.0);
    EXPECT_EQ(st.scenario, "gate_reach_3");
    const auto all = test::decodeAll<sim_status_t>(out, transport::kSimStatus);
    ASSERT_FALSE(all.empty());
    EXPECT_EQ(all.back().state, +sim_status_t::STATE_FINISHED);
    EXPECT_EQ(all.back().utime, test::kStart + 2000000);
    EXPECT_EQ(all.front().state, +sim_status_t::STATE_RUNNING);
    EXPECT_NEAR(all.front().progress, 0.05, 1e-9);
  }
  {
    Scenario sc = test::hoverScenario(10.0);
    sc.initial.p_w.z() = 1.0;
    Simulator sim(test::quietParams(), sc, test::kStart);
    sim.setCameraEnabled(false);
    RecordingPublisher out;
    std::int64_t cmd_t = test::kStart;
    test::run(sim, 5.0, out, [&](std::int64_t now) {
      if ((now - test::kStart) % 50000 == 0)
        sim.applyControl(test::command(cmd_t += 50000, 8.5, Vec3::Zero()), now);
    });
    EXPECT_TRUE(sim.done());
    const auto st = sim.status();
    EXPECT_EQ(st.state, +sim_status_t::STATE_FAILED);
    EXPECT_NE(st.reason.find("min_altitude_m"), std::string::npos) << st.reason;
    EXPECT_LT(sim.state().p_w.z(), 0.3);
    EXPECT_GT(sim.state().p_w.z(), 0.28);
    const auto all = test::decodeAll<sim_status_t>(out, transport::kSimStatus);
    EXPECT_EQ(all.back().state, +sim_status_t::STATE_FAILED);
  }
}

TEST(Status, AFailsafeLandingDescentIsNotAnAltitudeFailure) {
  // The same 0.5 m/s sink from 1 m through min_altitude_m 0.3 m: a failure when the mission flies
  // it, the intent once a failsafe's landing descent has begun (the controller's velocity hold in
  // PHASE_DESCEND, or the autopilot's own descent after a CONTROL timeout).
  const auto fly = [](std::int8_t mode, std::int8_t phase, bool stop_commanding) {
    Scenario sc = test::hoverScenario(12.0);
    sc.initial.p_w.z() = 1.0;
    SimParams p = test::quietParams();
    p.command.failsafe_hover_s = 0.0;
    Simulator sim(p, sc, test::kStart);
    sim.setCameraEnabled(false);
    RecordingPublisher out;
    std::int64_t cmd_t = test::kStart;
    test::run(sim, 8.0, out, [&](std::int64_t now) {
      if (stop_commanding && now - test::kStart > 200000) return;
      if ((now - test::kStart) % 50000 == 0) {
        // Mass-normalised thrust for a slow sink: 0.2 m/s² under g.
        sim.applyControl(test::command(cmd_t += 50000, 9.6, Vec3::Zero(), mode, phase), now);
      }
    });
    return std::make_pair(sim.status(), sim.lastTouchdown());
  };
  const auto [mpc, mpc_td] =
      fly(control_cmd_t::MODE_MPC, control_cmd_t::PHASE_NONE, /*stop_commanding=*/false);
  EXPECT_EQ(mpc.state, +sim_status_t::STATE_FAILED);
  EXPECT_NE(mpc.reason.find("min_altitude_m"), std::string::npos) << mpc.reason;

  const auto [hold, hold_td] = fly(control_cmd_t::MODE_VELOCITY_HOLD,
                                   control_cmd_t::PHASE_DESCEND, /*stop_commanding=*/false);
  EXPECT_NE(hold.state, +sim_status_t::STATE_FAILED) << hold.reason;
  EXPECT_TRUE(hold_td.has_value());

  const auto [timeout, timeout_td] =
      fly(control_cmd_t::MODE_MPC, control_cmd_t::PHASE_NONE, /*stop_commanding=*/true);
  EXPECT_NE(timeout.state, +sim_status_t::STATE_FAILED) << timeout.reason;
  ASSERT_TRUE(timeout_td.has_value());
  EXPECT_LE(timeout_td->speed_mps, 0.8);
}

}  // namespace
}  // namespace pcvpc::sim
