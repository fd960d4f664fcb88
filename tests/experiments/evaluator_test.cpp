// The flight evaluator: where the image ends (against the pinhole camera) and its success
// criteria on hand-made message streams, independent of the flight stack.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "pcvpc/experiments/evaluator.hpp"
#include "pcvpc/model/camera.hpp"
#include "pcvpc/reference_t.hpp"
#include "pcvpc/sim/truth_channel.hpp"
#include "pcvpc/tag_detection_t.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/truth_t.hpp"

namespace pcvpc::experiments {
namespace {

TEST(ImageBounds, EdgesAreWherePinholeCameraSaysTheImageEndsAndFovIsTheOcps) {
  // An asymmetric camera; PinholeCamera::inImage is the oracle for the edges.
  model::CameraIntrinsics k;
  k.width_px = 800;
  k.height_px = 600;
  k.fx_px = 400.0;
  k.fy_px = 380.0;
  k.cx_px = 410.0;
  k.cy_px = 290.0;
  controller::OcpParams ocp;
  ocp.s_min = model::Vec2(-0.7, -0.4);
  ocp.s_max = model::Vec2(0.8, 0.45);
  const ImageBounds b = ImageBounds::of(k, ocp);
  const model::PinholeCamera cam(k);
  const double eps = 1e-9;
  for (int axis = 0; axis < 2; ++axis) {
    for (const double edge : {b.edge_min[axis], b.edge_max[axis]}) {
      const double inward = edge == b.edge_min[axis] ? 1.0 : -1.0;
      model::Vec2 inside = model::Vec2::Zero(), outside = model::Vec2::Zero();
      inside[axis] = edge + inward * eps;
      outside[axis] = edge - inward * 1e-6;
      EXPECT_TRUE(cam.inImage(cam.normalisedToPixel(inside))) << "axis " << axis << " at " << edge;
      EXPECT_FALSE(cam.inImage(cam.normalisedToPixel(outside)))
          << "axis " << axis << " at " << edge;
    }
  }
  EXPECT_EQ(b.fov_min, ocp.s_min);
  EXPECT_EQ(b.fov_max, ocp.s_max);
  // The margin is the distance to the nearest edge, negative outside.
  EXPECT_NEAR(b.marginToEdge(0.0, 0.0),
              std::min({-b.edge_min.x(), b.edge_max.x(), -b.edge_min.y(), b.edge_max.y()}), 1e-12);
  EXPECT_NEAR(b.marginToEdge(b.edge_max.x() - 0.1, 0.0), 0.1, 1e-12);
  EXPECT_NEAR(b.marginToEdge(0.0, b.edge_min.y() - 0.2), -0.2, 1e-12);
}

// --- Evaluator on hand-made streams (independent of the flight stack) ---------------------------

template <class Msg>
void feed(FlightEvaluator& e, const std::string& ch, const Msg& m) {
  std::vector<std::uint8_t> b(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  e.observe(ch, m.utime, b.data(), static_cast<int>(b.size()));
}

truth_t truthAt(std::int64_t utime, const model::Vec3& p, const model::Vec3& v) {
  truth_t t{};
  t.utime = utime;
  for (int i = 0; i < 3; ++i) {
    t.p_w[i] = p[i];
    t.v_w[i] = v[i];
  }
  t.q_wb[0] = 1;
  t.landmark_q_wl[0] = 1;
  t.q_cl[0] = 1;
  t.d_true = 2;
  t.tag_in_view = true;
  return t;
}

tag_detection_t tagAt(std::int64_t utime, bool detected) {
  tag_detection_t m{};
  m.utime = utime;
  m.detected = detected;
  m.bearing[2] = 1;
  m.q_cl[0] = 1;
  m.q_ct[0] = 1;
  m.distance = 2;
  m.reason = detected ? "" : "no_tag";
  return m;
}

/// A REFERENCE whose node 0 is at utime, mission time 0 (a one-interval horizon, the smallest
/// plausible one).
reference_t referenceAt(std::int64_t utime) {
  reference_t m{};
  m.utime = utime;
  m.num_nodes = 2;
  m.dt = 0.05;
  m.mission_time_s = 0;
  m.s_star.assign(2, std::vector<double>(2, 0.0));
  m.d_star.assign(2, 2.0);
  m.v_star.assign(2, std::vector<double>(3, 0.0));
  m.q_star.assign(2, std::vector<double>{1, 0, 0, 0});
  return m;
}

TEST(FlightEvaluator, GateReachConvergenceTimeAndAverageSpeed) {
  EvaluationSpec spec;
  spec.goal_p_w = model::Vec3(4, 0, 3);
  FlightEvaluator e(spec);
  // 0→4 m along x at 1 m/s over 4 s, then hover at the goal for 2 s.
  for (int k = 0; k <= 600; ++k) {
    const double t = 0.01 * k;
    const double x = std::min(t, 4.0);
    feed(e, sim::kSimTruth,
         truthAt(1000000 + 10000 * k, model::Vec3(x, 0, 3), model::Vec3(t < 4 ? 1.0 : 0.0, 0, 0)));
    if (k % 3 == 0) feed(e, transport::kTag, tagAt(1000000 + 10000 * k, true));
  }
  const auto s = e.summary();
  EXPECT_TRUE(s.success) << s.reason;
  EXPECT_NEAR(s.time_to_converge_s, 4.0, 0.02);  // |v| < 0.3 only once stopped, |p - goal| < 0.3
  EXPECT_NEAR(s.average_speed_mps, 1.0, 0.02);
  EXPECT_EQ(s.frames, s.detections);
}

TEST(FlightEvaluator, TrajectoryFailsOnTagLossLongerThanLimit) {
  EvaluationSpec spec;
  spec.kind = EvaluationSpec::Kind::kTrajectory;
  model::WaypointSpec w;
  w.points_w = {model::Vec3(0, 0, 3), model::Vec3(5, 0, 3)};
  w.v_max_mps = 2;
  spec.trajectory = std::make_shared<model::WaypointTrajectory>(w);
  FlightEvaluator e(spec);
  feed(e, transport::kReference, referenceAt(1000000));
  for (int k = 0; k <= 300; ++k) {
    const auto t = 1000000 + 10000 * k;
    const auto r = spec.trajectory->sample(0.01 * k);
    feed(e, sim::kSimTruth, truthAt(t, r.p_w, r.v_w));
    // Frames every 30 ms; frames in [1.0, 1.3) s are missed: a 0.3 s loss.
    if (k % 3 == 0) feed(e, transport::kTag, tagAt(t, !(k >= 100 && k < 130)));
  }
  const auto s = e.summary();
  EXPECT_FALSE(s.success);
  EXPECT_NEAR(s.tag_lost_longest_s, 0.30, 1e-6);
  EXPECT_NE(s.reason.find("tag lost"), std::string::npos) << s.reason;
  EXPECT_NEAR(s.tracking_max_m, 0.0, 1e-9);
}

TEST(FlightEvaluator, TrajectoryFailsOnTrackingError) {
  EvaluationSpec spec;
  spec.kind = EvaluationSpec::Kind::kTrajectory;
  model::WaypointSpec w;
  w.points_w = {model::Vec3(0, 0, 3), model::Vec3(5, 0, 3)};
  spec.trajectory = std::make_shared<model::WaypointTrajectory>(w);
  FlightEvaluator e(spec);
  feed(e, transport::kReference, referenceAt(1000000));
  for (int k = 0; k <= 100; ++k) {
    const auto r = spec.trajectory->sample(0.01 * k);
    feed(e, sim::kSimTruth, truthAt(1000000 + 10000 * k, r.p_w + model::Vec3(0, 2.0, 0), r.v_w));
    if (k % 3 == 0) feed(e, transport::kTag, tagAt(1000000 + 10000 * k, true));
  }
  const auto s = e.summary();
  EXPECT_FALSE(s.success);
  EXPECT_NEAR(s.tracking_max_m, 2.0, 1e-9);
  EXPECT_NE(s.reason.find("tracking error"), std::string::npos) << s.reason;
}

}  // namespace
}  // namespace pcvpc::experiments
