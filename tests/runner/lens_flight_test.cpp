// Lockstep flights through the lenses CAMERA carries: the default mission (quarter_circle) and the
// five Table I gate reaches, each flown with the default pinhole camera, a barrel plumb-bob lens
// (k1 = −0.3, k2 = 0.1 at the default intrinsics) and a 150° equidistant fisheye (corner 75° off
// the axis), the sim ray-casting every frame through the lens and perception undistorting with
// the frame's own model. Every flight must succeed as the pinhole flight does, every CAMERA frame
// must carry the lens it was rendered with, and the controller must know the lens (its FOV bound
// is clamped inside the lens's undistorted image).
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <tuple>

#include "pcvpc/controller/mpc_controller.hpp"
#include "pcvpc/image_t.hpp"
#include "pcvpc/model/fov_bound.hpp"
#include "pcvpc/runner/trial.hpp"
#include "pcvpc/transport/channels.hpp"

namespace pcvpc::runner {
namespace {

enum class Lens { kPinhole, kBarrel, kFisheye };

const char* nameOf(Lens l) {
  return l == Lens::kPinhole ? "pinhole" : l == Lens::kBarrel ? "barrel" : "fisheye";
}

model::CameraIntrinsics intrinsicsOf(Lens l) {
  model::CameraIntrinsics k;
  if (l == Lens::kBarrel) k.distortion = {-0.3, 0.1, 0, 0, 0};
  if (l == Lens::kFisheye) {
    // θ_d = θ (k = 0): the image corner, 400 px from the centre, at 75° off the axis.
    k.fx_px = k.fy_px = 400.0 / (75.0 * M_PI / 180.0);
    k = model::withLens(k, model::LensModel::kEquidistant, {0, 0, 0, 0, 0, 0, 0, 0});
  }
  return k;
}

struct Flown {
  TrialOutcome outcome;
  int frames = 0;
  int frames_with_lens = 0;
};

Flown fly(const std::string& scenario, Lens lens) {
  TrialConfig tc;
  tc.mission = loadMission(scenario);
  tc.stack.sim.camera = intrinsicsOf(lens);
  tc.stack.controller.camera = intrinsicsOf(lens);
  tc.controller_log = false;
  Flown f;
  const model::PinholeCamera cam(intrinsicsOf(lens));
  tc.observer = [&f, &cam](const std::string& channel, std::int64_t, const void* data, int size) {
    if (channel != transport::kCamera) return;
    image_t m;
    if (m.decode(data, 0, size) < 0) return;
    ++f.frames;
    bool same = m.distortion_model == static_cast<std::int8_t>(cam.lensModel()) &&
                m.fx == cam.intrinsics().fx_px;
    for (int i = 0; i < 8; ++i) same = same && m.distortion_ext[i] == cam.lensCoefficients()[i];
    if (same) ++f.frames_with_lens;
  };
  f.outcome = runTrial(tc);
  return f;
}

class LensFlight : public ::testing::TestWithParam<std::tuple<std::string, Lens>> {};

TEST_P(LensFlight, SucceedsAsThePinholeFlightDoes) {
  const auto& [scenario, lens] = GetParam();
  const Flown f = fly(scenario, lens);
  const evaluation::FlightSummary& s = f.outcome.summary;
  const auto opt = [](const std::optional<double>& v) { return v ? *v : NAN; };
  std::printf(
      "%s %s: success %d (%s); converge %.2f s, avg speed %.2f m/s, final error %.3f m; "
      "tracking rmse %.3f max %.3f m; max altitude change %.3f m; tag lost longest %.3f s; "
      "min true FOV margin %.3f; frames %d\n",
      scenario.c_str(), nameOf(lens), s.success ? 1 : 0, s.reason.c_str(),
      opt(s.time_to_converge_s), opt(s.average_speed_mps), opt(s.final_position_error_m),
      opt(s.tracking_rmse_m), opt(s.tracking_max_m), opt(s.max_altitude_change_m),
      opt(s.tag_lost_longest_s), opt(s.min_true_fov_margin), f.frames);
  EXPECT_TRUE(s.success) << scenario << " " << nameOf(lens) << ": " << s.reason;
  ASSERT_GT(f.frames, 100);
  EXPECT_EQ(f.frames_with_lens, f.frames) << "CAMERA frames without the sim's lens";
}

INSTANTIATE_TEST_SUITE_P(
    DefaultMissionAndTableI, LensFlight,
    ::testing::Combine(::testing::Values("quarter_circle", "gate_reach_1", "gate_reach_2",
                                         "gate_reach_3", "gate_reach_4", "gate_reach_5"),
                       ::testing::Values(Lens::kPinhole, Lens::kBarrel, Lens::kFisheye)),
    [](const ::testing::TestParamInfo<LensFlight::ParamType>& info) {
      return std::get<0>(info.param) + "_" + nameOf(std::get<1>(info.param));
    });

TEST(LensFlightController, TheControllerClampsAnFovBoundTheLensCannotSee) {
  // A pincushion lens pulls the image edges in below a bound at the pinhole edges: the controller
  // built with that camera flies the clamped bound and says so.
  controller::ControllerParams p;
  p.camera.distortion = {0.12, 0.02, 0, 0, 0};
  p.ocp.s_max = model::Vec2(1.15, 0.85);
  p.ocp.s_min = -p.ocp.s_max;
  std::string warning;
  const controller::ControllerParams flown = controller::withLensFovBound(p, &warning);
  const model::LensFovBound b =
      model::lensFovBound(model::PinholeCamera(p.camera), p.ocp.s_min, p.ocp.s_max);
  EXPECT_TRUE(b.clamped);
  EXPECT_EQ(flown.ocp.s_max, b.s_max);
  EXPECT_EQ(flown.ocp.s_min, b.s_min);
  EXPECT_LT(flown.ocp.s_max.x(), 1.15);
  EXPECT_NE(warning.find("clamped to"), std::string::npos) << warning;
  const controller::MpcController mpc(p);
  EXPECT_EQ(mpc.fovWarning(), warning);
  // The flights' lenses see the default bound: nothing is clamped.
  for (Lens l : {Lens::kBarrel, Lens::kFisheye}) {
    controller::ControllerParams d;
    d.camera = intrinsicsOf(l);
    std::string w;
    const controller::ControllerParams same = controller::withLensFovBound(d, &w);
    EXPECT_TRUE(w.empty()) << nameOf(l) << ": " << w;
    EXPECT_EQ(same.ocp.s_max, d.ocp.s_max);
  }
}

}  // namespace
}  // namespace pcvpc::runner
