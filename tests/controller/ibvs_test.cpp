// IBVS baseline: the classical control law against ViSP's vpServo (independent implementation of
// the interaction matrix and of v = -λ L⁺ e), the translational law against the geometry of a
// static point seen from a translating camera, the velocity controller's signs and bounds, and the
// node's interface (estimate only, modes, input hygiene, no ground truth).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <visp3/visual_features/vpFeaturePoint.h>
#include <visp3/vs/vpServo.h>

#include "pcvpc/control_cmd_t.hpp"
#include "pcvpc/controller/ibvs/ibvs_controller_node.hpp"
#include "pcvpc/controller/ibvs/ibvs_law.hpp"
#include "pcvpc/controller/reference_generator.hpp"
#include "pcvpc/model/bearing.hpp"
#include "pcvpc/model/interaction.hpp"
#include "pcvpc/reference_t.hpp"
#include "pcvpc/state_estimate_t.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/publisher.hpp"

namespace {

using pcvpc::model::Quat;
using pcvpc::model::Vec2;
using pcvpc::model::Vec3;
namespace controller = pcvpc::controller;

TEST(IbvsLaw, SixDofCommandMatchesVispServo) {
  // ViSP: vpServo EYEINHAND_CAMERA, interaction at the current feature, pseudo-inverse:
  // v = -λ L⁺ (s - s*), L from vpFeaturePoint (its own implementation of the point matrix).
  const double cases[][5] = {// x, y, Z, x*, y*
                             {0.1, -0.2, 2.0, 0.0, 0.0},
                             {-0.6, 0.4, 7.5, 0.1, 0.05},
                             {0.9, 0.7, 0.8, -0.3, 0.2},
                             {0.0, 0.0, 3.0, 0.5, -0.5},
                             {-1.1, -0.8, 12.0, 0.0, 0.0}};
  for (const auto& c : cases) {
    for (double lambda : {0.5, 1.7}) {
      vpServo task;
      task.setServo(vpServo::EYEINHAND_CAMERA);
      task.setInteractionMatrixType(vpServo::CURRENT, vpServo::PSEUDO_INVERSE);
      task.setLambda(lambda);
      vpFeaturePoint p, pd;
      p.buildFrom(c[0], c[1], c[2]);
      pd.buildFrom(c[3], c[4], 2.0);
      task.addFeature(p, pd);
      const vpColVector v_visp = task.computeControlLaw();
      ASSERT_EQ(v_visp.getRows(), 6u);
      const controller::Vec6 v =
          controller::ibvsCameraTwist(Vec2(c[0], c[1]), Vec2(c[3], c[4]), c[2], lambda);
      for (int i = 0; i < 6; ++i)
        EXPECT_NEAR(v[i], v_visp[i], 1e-10) << "component " << i << " case x=" << c[0];
      // And the interaction matrix itself.
      const vpMatrix Lv = p.interaction();
      const auto L = pcvpc::model::pointInteractionMatrix(c[0], c[1], c[2]);
      for (int r = 0; r < 2; ++r) {
        for (int k = 0; k < 6; ++k) EXPECT_NEAR(L(r, k), Lv[r][k], 1e-14);
      }
    }
  }
}

TEST(IbvsLaw, TranslationalLawDecouplesImageAndDistanceByGeometry) {
  // Oracle: a static point P seen from a camera translating with velocity v (no rotation):
  // P(t) = P - v t, s(t) = [P(t)]_z, d(t) = |P(t)|. The law must give ṡ = -λ (s - s*) and
  // ḋ = -λ_d (d - d*) exactly (central differences).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec3 P(2.0 * u(rng), 1.5 * u(rng), 3.0 + 4.0 * (u(rng) + 1.0));
    const Vec2 s = pcvpc::model::homogeneous(P);
    const Vec2 s_star(0.3 * u(rng), 0.3 * u(rng));
    const double d = P.norm(), d_star = 2.0 + u(rng);
    const double lambda = 1.3, lambda_d = 0.7;
    const Vec3 v = controller::ibvsTranslationalVelocity(s, s_star, P.z(), P.normalized(), d,
                                                         d_star, lambda, lambda_d);
    const double h = 1e-6;
    const Vec3 Pp = P - v * h, Pm = P + v * h;
    const Vec2 s_dot = (pcvpc::model::homogeneous(Pp) - pcvpc::model::homogeneous(Pm)) / (2 * h);
    const double d_dot = (Pp.norm() - Pm.norm()) / (2 * h);
    EXPECT_NEAR(s_dot.x(), -lambda * (s - s_star).x(), 1e-6);
    EXPECT_NEAR(s_dot.y(), -lambda * (s - s_star).y(), 1e-6);
    EXPECT_NEAR(d_dot, -lambda_d * (d - d_star), 1e-6);
  }
}

/// A gate-reach reference (s* = 0, d* = 2, v* = 0, level, yaw 0).
controller::HorizonReference gateReference(const controller::ControllerParams& cp) {
  controller::ReferenceGenerator gen(cp.mission, cp.camera_mount);
  controller::HorizonReference ref;
  gen.generate(0.0, 1, 0.05, &ref);
  return ref;
}

/// Bearing quaternion in the real camera of a landmark at p_l seen from body pose (p, q_wb).
Quat bearingOf(const Vec3& p_l, const Vec3& p, const Quat& q_wb, const pcvpc::model::CameraMount& m,
               double* d) {
  const Vec3 p_c = m.q_bc.conjugate() * (q_wb.conjugate() * (p_l - p) - m.p_cb_b);
  *d = p_c.norm();
  return pcvpc::model::bearingQuatFromVector(p_c);
}

TEST(IbvsLaw, HoversAtTheGoalAndFliesTowardsAFarLandmark) {
  controller::ControllerParams cp;
  const controller::IbvsParams ip;
  const controller::IbvsLaw law(ip, cp);
  const auto ref = gateReference(cp);
  const Vec3 landmark(6.0, 0.0, 3.0);  // anywhere: the law sees only the bearing and distance
  // At the goal: the body position where a level, yaw-0 camera sees the tag at s* = 0, d = d*.
  const Vec3 goal = landmark - cp.mission.d_star_m * (cp.camera_mount.q_bc * Vec3::UnitZ()) -
                    cp.camera_mount.p_cb_b;
  double d = 0;
  Quat q_cl = bearingOf(landmark, goal, Quat::Identity(), cp.camera_mount, &d);
  auto o = law.command(Vec3::Zero(), Quat::Identity(), q_cl, d, ref);
  EXPECT_NEAR(o.s_v.norm(), 0.0, 1e-12);
  EXPECT_NEAR(o.d, 2.0, 1e-12);
  EXPECT_NEAR(o.u[0], pcvpc::model::kGravity, 1e-9);
  EXPECT_NEAR(o.u.tail<3>().norm(), 0.0, 1e-9);

  // 6 m further back, same line: fly +x_W at the feedback speed limit, pitch nose down (+ω_y).
  q_cl = bearingOf(landmark, goal - Vec3(6, 0, 0), Quat::Identity(), cp.camera_mount, &d);
  o = law.command(Vec3::Zero(), Quat::Identity(), q_cl, d, ref);
  EXPECT_NEAR(o.v_cmd_w.x(), ip.max_feedback_speed_mps, 1e-9);
  EXPECT_NEAR(o.v_cmd_w.y(), 0.0, 1e-9);
  EXPECT_GT(o.a_cmd_w.x(), 0.0);
  EXPECT_GT(o.u[2], 0.0);
  EXPECT_NEAR(o.yaw_cmd_rad, 0.0, 1e-9);

  // Landmark to the left (+y_W) and ahead: move towards +y, turn left (yaw > 0, ω_z > 0).
  q_cl = bearingOf(landmark, goal - Vec3(4, 3, 0), Quat::Identity(), cp.camera_mount, &d);
  o = law.command(Vec3::Zero(), Quat::Identity(), q_cl, d, ref);
  EXPECT_GT(o.v_cmd_w.y(), 0.0);
  EXPECT_NEAR(o.yaw_cmd_rad, std::atan2(3.0, 6.0),
              1e-9);  // camera at (0, -3, 3), landmark (6, 0, 3)
  EXPECT_GT(o.u[3], 0.0);
}

TEST(IbvsLaw, RespectsTheControllerBounds) {
  controller::ControllerParams cp;
  cp.ocp.thrust_min_m_s2 = 0.5;
  cp.ocp.thrust_max_m_s2 = 3.0;
  cp.ocp.omega_max_rad_s = Vec3(0.2, 0.3, 0.1);
  const controller::IbvsLaw law(controller::IbvsParams(), cp);
  const auto ref = gateReference(cp);
  double d = 0;
  const Quat q_wb = pcvpc::model::fromEulerZyx(0.4, -0.3, 1.0);
  const Quat q_cl = bearingOf(Vec3(6, 0, 3), Vec3(-2, 5, 1), q_wb, cp.camera_mount, &d);
  const auto o = law.command(Vec3(1, -2, 0.5), q_wb, q_cl, d, ref);
  EXPECT_GE(o.u[0], 0.5);
  EXPECT_LE(o.u[0], 3.0);
  for (int i = 0; i < 3; ++i) EXPECT_LE(std::abs(o.u[1 + i]), cp.ocp.omega_max_rad_s[i] + 1e-12);
}

pcvpc::state_estimate_t estimate(std::int64_t utime, bool feature_valid) {
  pcvpc::state_estimate_t e{};
  e.utime = utime;
  e.q_wb[0] = 1.0;
  e.q_cl[0] = 1.0;
  e.distance = 5.0;
  e.feature_valid = feature_valid;
  return e;
}

template <class Msg>
std::vector<std::uint8_t> encode(const Msg& m) {
  std::vector<std::uint8_t> b(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

struct Published {
  std::vector<pcvpc::control_cmd_t> controls;
  std::vector<pcvpc::reference_t> references;
};

Published decodeAll(const pcvpc::transport::RecordingPublisher& pub) {
  Published p;
  for (const auto& r : pub.records) {
    if (r.channel == pcvpc::transport::kControl) {
      pcvpc::control_cmd_t c;
      EXPECT_EQ(c.decode(r.data.data(), 0, static_cast<int>(r.data.size())),
                static_cast<int>(r.data.size()));
      p.controls.push_back(c);
    } else if (r.channel == pcvpc::transport::kReference) {
      pcvpc::reference_t m;
      EXPECT_EQ(m.decode(r.data.data(), 0, static_cast<int>(r.data.size())),
                static_cast<int>(r.data.size()));
      p.references.push_back(m);
    } else {
      ADD_FAILURE() << "unexpected channel " << r.channel;
    }
  }
  return p;
}

TEST(IbvsNode, UsesTheEstimateOnlyWithModesAndHygiene) {
  controller::ControllerParams cp;
  controller::IbvsControllerNode node(controller::IbvsParams(), cp);
  EXPECT_EQ(node.name(), "controller");
  ASSERT_EQ(node.inputChannels(), std::vector<std::string>{pcvpc::transport::kStateEstimate});
  EXPECT_EQ(node.tickPeriodUs(), 20000);
  pcvpc::transport::RecordingPublisher pub;
  const std::int64_t t0 = 5'000'000;

  node.tick(t0, pub);  // no estimate yet
  // Garbage, non-finite and out-of-order inputs are counted and dropped.
  const std::uint8_t junk[] = {1, 2, 3, 4, 5};
  node.receive(pcvpc::transport::kStateEstimate, junk, sizeof junk, t0, pub);
  EXPECT_EQ(node.counters().dropped_decode, 1);
  auto bad = estimate(t0, true);
  bad.v_w[1] = NAN;
  auto b = encode(bad);
  node.receive(pcvpc::transport::kStateEstimate, b.data(), static_cast<int>(b.size()), t0, pub);
  EXPECT_EQ(node.counters().dropped_nonfinite, 1);

  b = encode(estimate(t0 + 10000, true));
  node.receive(pcvpc::transport::kStateEstimate, b.data(), static_cast<int>(b.size()), t0 + 10000,
               pub);
  b = encode(estimate(t0 + 5000, true));
  node.receive(pcvpc::transport::kStateEstimate, b.data(), static_cast<int>(b.size()), t0 + 12000,
               pub);
  EXPECT_EQ(node.counters().dropped_order, 1);
  node.tick(t0 + 20000, pub);   // fresh estimate, valid feature: IBVS command + REFERENCE
  node.tick(t0 + 500000, pub);  // estimate 0.49 s old: failsafe
  b = encode(estimate(t0 + 600000, false));
  node.receive(pcvpc::transport::kStateEstimate, b.data(), static_cast<int>(b.size()), t0 + 600000,
               pub);
  node.tick(t0 + 620000, pub);  // feature invalid: failsafe

  const Published p = decodeAll(pub);
  ASSERT_EQ(p.controls.size(), 4u);
  EXPECT_EQ(p.controls[0].mode, +pcvpc::control_cmd_t::MODE_IDLE);
  EXPECT_EQ(+p.controls[1].mode, +pcvpc::control_cmd_t::MODE_MPC);
  EXPECT_EQ(p.controls[1].estimate_utime, t0 + 10000);
  EXPECT_EQ(+p.controls[2].mode, +pcvpc::control_cmd_t::MODE_FAILSAFE);
  EXPECT_EQ(+p.controls[3].mode, +pcvpc::control_cmd_t::MODE_FAILSAFE);
  for (const auto& c : p.controls) {
    EXPECT_TRUE(std::isfinite(c.thrust));
    EXPECT_GE(c.thrust, cp.ocp.thrust_min_m_s2);
    EXPECT_LE(c.thrust, cp.ocp.thrust_max_m_s2);
  }
  // Far (d = 5 > d* = 2) straight ahead: the command pitches towards the landmark.
  EXPECT_GT(p.controls[1].omega_b[1], 0.0);
  ASSERT_EQ(p.references.size(), 1u);
  EXPECT_EQ(p.references[0].utime, t0 + 20000);
  EXPECT_NEAR(p.references[0].mission_time_s, 0.01,
              1e-9);  // mission clock from the first ready estimate (arming)
  EXPECT_NEAR(p.references[0].d_star[0], cp.mission.d_star_m, 1e-12);
}

TEST(IbvsNode, SourceNeverNamesTheGroundTruth) {
  int files = 0;
  for (const char* f :
       {"controller/include/pcvpc/controller/ibvs/ibvs_law.hpp",
        "controller/include/pcvpc/controller/ibvs/ibvs_controller_node.hpp",
        "controller/src/ibvs/ibvs_law.cpp", "controller/src/ibvs/ibvs_controller_node.cpp"}) {
    std::ifstream in(std::filesystem::path(PCVPC_SOURCE_DIR) / f);
    ASSERT_TRUE(in.good()) << f;
    std::stringstream ss;
    ss << in.rdbuf();
    ++files;
    for (const char* forbidden : {"SIM_TRUTH", "truth_t", "truth_channel", "kSimTruth"}) {
      EXPECT_EQ(ss.str().find(forbidden), std::string::npos) << f << " mentions " << forbidden;
    }
  }
  EXPECT_EQ(files, 4);
}

}  // namespace
