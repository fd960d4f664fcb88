// pcvpc_experiment reads a scenario's vehicle: and node sections as every tool does
// (runner::stackFor): a --scenario file's vehicle is flown, under the keys --config holds.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "pcvpc/experiments/experiment.hpp"
#include "pcvpc/model/camera.hpp"
#include "pcvpc/params/params.hpp"

namespace pcvpc::experiments {
namespace {

namespace fs = std::filesystem;

TEST(ScenarioVehicleExperiments, AScenarioFilesVehicleIsFlownUnderWhatConfigHolds) {
  const fs::path dir = fs::path(PCVPC_BINARY_DIR) / "tests" / "experiment_stack";
  fs::create_directories(dir);
  const std::string arc = (dir / "tilted_arc.yaml").string();
  std::ofstream(arc) << "name: tilted_arc\ninitial: {at_path_start: true}\n"
                        "landmark: {p_w: [6, 0, 3]}\n"
                        "mission: {type: trajectory, trajectory: arc, speed_mps: 4}\n"
                        "vehicle: {camera_mount: {uptilt_deg: 20}}\n"
                        "estimator: {tag_size_m: 0.9}\n";
  const std::string config = (dir / "config.yaml").string();
  std::ofstream(config) << "controller:\n  camera_mount: {q_bc: [0.5, -0.5, 0.5, -0.5]}\n"
                           "estimator: {gate_chi2_tag_orientation: 20.0}\n";
  const model::Quat tilted = model::tiltedUp(model::CameraMount(), 20.0 * M_PI / 180.0).q_bc;

  // One --scenario file: the experiment's stack is that scenario's.
  ExperimentOptions opt;
  opt.scenarios = {arc};
  opt.loadConfig("");
  EXPECT_LT(opt.stack.sim.camera_mount.q_bc.angularDistance(tilted), 1e-12);
  EXPECT_LT(opt.stack.estimator.camera_mount.q_bc.angularDistance(tilted), 1e-12);
  EXPECT_LT(opt.stack.controller.camera_mount.q_bc.angularDistance(tilted), 1e-12);
  EXPECT_EQ(opt.stack.estimator.tag_size_m, 0.9);
  // With a --config: its keys over the scenario's, the scenario's over the defaults.
  opt.loadConfig(config);
  EXPECT_LT(opt.stack.sim.camera_mount.q_bc.angularDistance(tilted), 1e-12);
  EXPECT_EQ(opt.stack.controller.camera_mount.q_bc.coeffs(), model::CameraMount().q_bc.coeffs());
  EXPECT_EQ(opt.stack.estimator.tag_size_m, 0.9);
  EXPECT_EQ(opt.stack.estimator.gate_chi2_tag_orientation, 20.0);
  // Each flight's stack is its own scenario's: the arc's vehicle, not another file's.
  ExperimentOptions plain;
  plain.loadConfig(config);
  const runner::StackParams flown = plain.stackFor(sim::loadScenario(arc));
  EXPECT_LT(flown.estimator.camera_mount.q_bc.angularDistance(tilted), 1e-12);
  EXPECT_EQ(flown.controller.camera_mount.q_bc.coeffs(), model::CameraMount().q_bc.coeffs());
  // A scenario with neither flies `stack` itself, key for key.
  EXPECT_EQ(params::toYaml(plain.stackFor(sim::loadScenario("quarter_circle"))),
            params::toYaml(plain.stack));
}

}  // namespace
}  // namespace pcvpc::experiments
