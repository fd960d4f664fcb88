// The formulation the controller flies: chosen by its mission (bestFormulation) unless a file or
// the code sets a switch — built-in default < the mission's choice < a file's key < code. The
// shipped config/controller.yaml, every default written out, leaves the choice to the mission;
// config/paper.yaml fixes the paper's formulation for every mission.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

#include "pcvpc/controller/controller_node.hpp"
#include "pcvpc/controller/controller_params.hpp"
#include "pcvpc/controller/mpc_controller.hpp"
#include "pcvpc/params/params.hpp"

namespace pcvpc::controller {
namespace {

struct MissionCase {
  const char* name;
  MissionParams mission;
  bool landmark_frame;  ///< ocp.landmark_orientation_objective, the mission's choice
  bool heading_camera;  ///< ocp.heading_virtual_camera, the mission's choice
};

MissionParams missionOf(const std::string& type, const std::string& trajectory = "arc") {
  MissionParams m;
  m.type = type;
  m.trajectory = trajectory;
  if (trajectory == "waypoints") m.waypoints_l = {-8, 0, 0, -6, 2, 0};
  return m;
}

std::vector<MissionCase> missionCases() {
  return {{"gate_reach", missionOf("gate_reach"), true, false},
          {"gate_sequence", missionOf("trajectory", "gates"), true, false},
          {"orbit", missionOf("trajectory", "orbit"), false, true},
          {"arc", missionOf("trajectory", "arc"), false, false},
          {"waypoints", missionOf("trajectory", "waypoints"), false, false},
          {"reference_image", missionOf("reference_image"), false, false}};
}

ControllerParams withMission(ControllerParams p, const MissionParams& m) {
  p.mission = m;
  return p;
}

TEST(Formulation, EachMissionFliesTheFormulationItsResultsShowBest) {
  for (const MissionCase& c : missionCases()) {
    const Formulation f = bestFormulation(c.mission);
    EXPECT_EQ(f.landmark_orientation_objective, c.landmark_frame) << c.name;
    EXPECT_EQ(f.heading_virtual_camera, c.heading_camera) << c.name;
    // Params built in code with no switch set fly it.
    const ControllerParams p = withMissionFormulation(withMission(ControllerParams(), c.mission));
    EXPECT_EQ(static_cast<bool>(p.ocp.landmark_orientation_objective), c.landmark_frame) << c.name;
    EXPECT_EQ(static_cast<bool>(p.ocp.heading_virtual_camera), c.heading_camera) << c.name;
    EXPECT_FALSE(p.ocp.landmark_orientation_objective.isSet()) << c.name;
  }
}

TEST(Formulation, TheShippedControllerFileLeavesTheChoiceToTheMission) {
  // config/controller.yaml is what fly.sh passes as the base of every flight's controller params.
  const ControllerParams shipped =
      params::loadParams<ControllerParams>(PCVPC_SOURCE_DIR "/config/controller.yaml");
  EXPECT_FALSE(shipped.ocp.landmark_orientation_objective.isSet());
  EXPECT_FALSE(shipped.ocp.heading_virtual_camera.isSet());
  for (const MissionCase& c : missionCases()) {
    const ControllerParams p = withMissionFormulation(withMission(shipped, c.mission));
    EXPECT_EQ(static_cast<bool>(p.ocp.landmark_orientation_objective), c.landmark_frame) << c.name;
    EXPECT_EQ(static_cast<bool>(p.ocp.heading_virtual_camera), c.heading_camera) << c.name;
  }
  // Loaded with its mission, a file reads as the controller will fly it.
  const ControllerParams orbit = params::loadParamsFromString<ControllerParams>(
      "mission: {type: trajectory, trajectory: orbit}\n", "orbit.yaml");
  EXPECT_TRUE(orbit.ocp.heading_virtual_camera);
  EXPECT_FALSE(orbit.ocp.landmark_orientation_objective);
  EXPECT_TRUE(params::loadParamsFromString<ControllerParams>("mission: {type: gate_reach}\n")
                  .ocp.landmark_orientation_objective);
}

TEST(Formulation, AFilesKeyAndTheCodeOverrideTheMission) {
  const ControllerParams file = params::loadParamsFromString<ControllerParams>(
      "ocp: {landmark_orientation_objective: false}\nmission: {type: gate_reach}\n", "f.yaml");
  EXPECT_FALSE(file.ocp.landmark_orientation_objective);
  EXPECT_FALSE(withMissionFormulation(file).ocp.landmark_orientation_objective);
  // The file's setting survives being written out and loaded again with another mission.
  ControllerParams moved = params::loadParamsFromString<ControllerParams>(params::toYaml(file));
  moved.mission = missionOf("trajectory", "gates");
  EXPECT_FALSE(withMissionFormulation(moved).ocp.landmark_orientation_objective);
  // A switch the mission would not choose, set on.
  const ControllerParams on = params::loadParamsFromString<ControllerParams>(
      "ocp: {heading_virtual_camera: true}\nmission: {type: trajectory}\n", "g.yaml");
  EXPECT_TRUE(withMissionFormulation(on).ocp.heading_virtual_camera);
  // Code (a command-line flag, an experiment) over everything.
  ControllerParams code = withMission(ControllerParams(), missionOf("trajectory", "orbit"));
  code.ocp.heading_virtual_camera = false;
  EXPECT_FALSE(withMissionFormulation(code).ocp.heading_virtual_camera);
}

TEST(Formulation, ThePaperFileFixesThePapersFormulationForEveryMission) {
  const YAML::Node paper = YAML::LoadFile(PCVPC_SOURCE_DIR "/config/paper.yaml");
  const ControllerParams p = params::loadParamsFromString<ControllerParams>(
      YAML::Dump(paper["controller"]), "config/paper.yaml: controller");
  EXPECT_TRUE(p.ocp.landmark_orientation_objective.isSet());
  EXPECT_TRUE(p.ocp.heading_virtual_camera.isSet());
  for (const MissionCase& c : missionCases()) {
    const ControllerParams flown = withMissionFormulation(withMission(p, c.mission));
    EXPECT_FALSE(flown.ocp.landmark_orientation_objective) << c.name;
    EXPECT_FALSE(flown.ocp.heading_virtual_camera) << c.name;
  }
}

TEST(Formulation, TheControllerFliesTheMissionsChoice) {
  ControllerParams orbit = withMission(ControllerParams(), missionOf("trajectory", "orbit"));
  EXPECT_TRUE(MpcController(orbit).referenceGenerator().headingVirtualCamera());
  EXPECT_TRUE(ControllerNode(orbit).params().ocp.heading_virtual_camera);
  orbit.ocp.heading_virtual_camera = false;  // set: kept
  EXPECT_FALSE(MpcController(orbit).referenceGenerator().headingVirtualCamera());
  const ControllerParams gate = withMission(ControllerParams(), missionOf("gate_reach"));
  EXPECT_TRUE(ControllerNode(gate).params().ocp.landmark_orientation_objective);
  EXPECT_FALSE(ControllerNode(gate).params().ocp.heading_virtual_camera);
}

}  // namespace
}  // namespace pcvpc::controller
