// The point-mass minimum time of an arc pass against closed forms: a straight line (r → ∞) is
// bang-bang at sqrt(c² − g²), T = 2 sqrt(L / a); on the 8 m quarter circle the bound the
// performance work quotes (2.086 s, 10.06 m/s peak = sqrt(r sqrt(c² − g²))).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "pcvpc/controller/reference_generator.hpp"
#include "pcvpc/experiments/fastest_arc.hpp"
#include "pcvpc/model/camera.hpp"
#include "pcvpc/params/params.hpp"

namespace pcvpc::experiments {
namespace {

TEST(PointMassPassTime, StraightLineIsBangBang) {
  const double g = 9.81, c = 16.0, L = 12.0;
  const double a = std::sqrt(c * c - g * g);
  EXPECT_NEAR(pointMassPassTime(1e9, L, c, g), 2.0 * std::sqrt(L / a), 1e-5);
}

TEST(PointMassPassTime, QuarterCircleOfEightMetres) {
  const double g = 9.81, c = 16.0, r = 8.0, L = r * M_PI / 2.0;
  const double T = pointMassPassTime(r, L, c, g);
  EXPECT_NEAR(T, 2.086, 0.002);
  // Slower than a line of the same length (the turn takes thrust), and than L / v_max at the
  // turn's speed limit v_max = sqrt(r sqrt(c² − g²)) (a pass from rest never averages v_max).
  EXPECT_GT(T, pointMassPassTime(1e9, L, c, g));
  EXPECT_GT(T, L / std::sqrt(r * std::sqrt(c * c - g * g)));
}

/// s_y of a landmark at the origin seen from (−r, 0, 0) while turning about it at speed v (the
/// attitude the centripetal acceleration needs, facing the landmark), camera tilted up by a.
double landmarkSyInTurn(double r, double v, double a, double g) {
  model::CameraMount mount;
  mount.p_cb_b.setZero();
  mount = model::tiltedUp(mount, a);
  const model::Vec3 p_w(-r, 0.0, 0.0);
  const model::Quat q_wb = controller::ReferenceGenerator::attitudeFromAcceleration(
      model::Vec3(v * v / r, 0.0, 0.0), 0.0, g);
  const model::Vec3 p_c = (q_wb * mount.q_bc).conjugate() * (model::Vec3::Zero() - p_w);
  EXPECT_GT(p_c.z(), 0.0);
  return p_c.y() / p_c.z();
}

TEST(FovLimitedCruiseSpeed, PutsTheLandmarkOnTheBoundOfTheImage) {
  const double g = 9.81, r = 8.0, s_min_y = -0.5;
  // Level camera: the body may pitch atan(0.5) towards the landmark, v² = r g / 2.
  EXPECT_NEAR(fovLimitedCruiseSpeed(r, s_min_y, 0.0, g), std::sqrt(r * g * 0.5), 1e-12);
  for (const double deg : {0.0, 10.0, 20.0, 25.0}) {
    const double a = deg * M_PI / 180.0;
    const double v = fovLimitedCruiseSpeed(r, s_min_y, a, g);
    EXPECT_NEAR(landmarkSyInTurn(r, v, a, g), s_min_y, 1e-9) << deg << "°";
    EXPECT_GT(landmarkSyInTurn(r, 0.95 * v, a, g), s_min_y) << deg << "°";
    EXPECT_LT(landmarkSyInTurn(r, 1.05 * v, a, g), s_min_y) << deg << "°";
  }
  // Tilted up by more than the bound's angle, the landmark is out of view even at rest.
  EXPECT_EQ(fovLimitedCruiseSpeed(r, s_min_y, -0.5, g), 0.0);
}


TEST(CameraUptiltVehicle, TheTiltedRowsFlyTheDefaultMountTiltedUpInEveryComponent) {
  // The experiment's tilted-camera rows set the vehicle in their scenario: every component gets
  // the forward mount turned up 20° about y_B, by hand R_y(−20°) ⊗ q_bc (the optical axis z_C,
  // x_B when level, rises by 20°).
  ExperimentOptions opt;
  const sim::Scenario s = withCameraUptilt(opt, sim::loadScenario("quarter_circle"), 20.0);
  const runner::StackParams stack = opt.stackFor(s);
  const double a = 20.0 * M_PI / 180.0;
  const model::Vec3 axis_b(std::cos(a), 0.0, std::sin(a));
  for (const model::CameraMount* m : {&stack.sim.camera_mount, &stack.estimator.camera_mount,
                                      &stack.controller.camera_mount}) {
    EXPECT_LT((m->q_bc * model::Vec3::UnitZ() - axis_b).norm(), 1e-12);
    EXPECT_LT((m->q_bc * model::Vec3::UnitX() - model::Vec3::UnitY() * -1.0).norm(), 1e-12);
    EXPECT_EQ(m->p_cb_b, model::CameraMount().p_cb_b);
  }
  // The level rows keep the scenario as it is.
  EXPECT_TRUE(withCameraUptilt(opt, sim::loadScenario("quarter_circle"), 0.0).vehicle.empty());
  // A --config that sets the mount would fly the tilted rows with another camera: refused,
  // naming the file and the key.
  const std::string path = PCVPC_BINARY_DIR "/tests/uptilt_mount_config.yaml";
  std::ofstream(path) << "estimator:\n  camera_mount: {q_bc: [0.5, -0.5, 0.5, -0.5]}\n";
  opt.loadConfig(path);
  try {
    withCameraUptilt(opt, sim::loadScenario("quarter_circle"), 20.0);
    ADD_FAILURE() << "a --config mount was accepted for a tilted row";
  } catch (const params::ConfigError& e) {
    EXPECT_EQ(e.key(), "estimator.camera_mount.q_bc") << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace pcvpc::experiments
