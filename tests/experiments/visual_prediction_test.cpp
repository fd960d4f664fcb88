// Visual prediction study: the constant-twist feature steps against Cartesian point kinematics,
// window predictions against a rigid-body geometric truth and against a model-consistent truth,
// the equivalence of relative depth and distance errors, and the rejection of unusable windows.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "pcvpc/experiments/visual_prediction.hpp"
#include "pcvpc/model/bearing.hpp"
#include "pcvpc/model/interaction.hpp"

namespace {

using pcvpc::model::Quat;
using pcvpc::model::State;
using pcvpc::model::Vec2;
using pcvpc::model::Vec3;
namespace model = pcvpc::model;
namespace experiments = pcvpc::experiments;

/// Oracle: a static point in the frame of a camera moving with constant twist (v_c, ω_c) in its
/// own frame obeys Ṗ = -v_c - ω_c × P; fine RK4 (independent of both feature models).
Vec3 cartesianPoint(Vec3 P, const Vec3& v_c, const Vec3& w_c, double T) {
  const int n = 2000;
  const double h = T / n;
  auto f = [&](const Vec3& p) -> Vec3 { return -v_c - w_c.cross(p); };
  for (int i = 0; i < n; ++i) {
    const Vec3 k1 = f(P), k2 = f(P + 0.5 * h * k1), k3 = f(P + 0.5 * h * k2), k4 = f(P + h * k3);
    P += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return P;
}

TEST(VisualPrediction, ConstantTwistStepsMatchCartesianPointKinematics) {
  const model::PcvpcModel m;  // default forward-looking mount with a lever arm
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec3 P(1.5 * u(rng), 1.0 * u(rng), 2.0 + 3.0 * (u(rng) + 1.0));
    const Vec3 v_c(3 * u(rng), 3 * u(rng), 3 * u(rng)), w_c(2 * u(rng), 2 * u(rng), 2 * u(rng));
    const double dt = 0.05;
    const Vec3 P1 = cartesianPoint(P, v_c, w_c, dt);

    Vec3 v_w, omega_b;
    experiments::bodyStateForTwist(m, v_c, w_c, &v_w, &omega_b);
    Vec3 vc2, wc2;
    m.cameraTwist(Quat::Identity(), v_w, omega_b, &vc2, &wc2);
    EXPECT_LT((vc2 - v_c).norm(), 1e-12);
    EXPECT_LT((wc2 - w_c).norm(), 1e-12);

    const State x =
        model::packState(v_w, Quat::Identity(), model::bearingQuatFromVector(P), P.norm());
    const model::StateView b =
        model::unpackState(experiments::bearingFeatureStepConstantTwist(m, x, omega_b, dt));
    EXPECT_LT((model::bearingOf(b.q_cl) - P1.normalized()).norm(), 1e-6) << trial;
    EXPECT_NEAR(b.d, P1.norm(), 1e-6) << trial;
    EXPECT_NEAR(b.q_cl.norm(), 1.0, 1e-12);
    EXPECT_LT((b.v_w - v_w).norm(), 1e-15);  // the body is frozen
    EXPECT_LT(b.q_wb.angularDistance(Quat::Identity()), 1e-15);

    const Vec3 h =
        model::homogeneousFeatureStep(Vec3(P.x() / P.z(), P.y() / P.z(), P.z()), v_c, w_c, dt);
    // RK4 at dt on the rational homogeneous flow: local error up to ~3e-6 here (bearing: < 1e-6).
    EXPECT_NEAR(h.x(), P1.x() / P1.z(), 1e-5);
    EXPECT_NEAR(h.y(), P1.y() / P1.z(), 1e-5);
    EXPECT_NEAR(h.z(), P1.z(), 1e-5);
  }
}

/// Geometric truth: a body moving with constant world velocity and constant body rate past a
/// landmark, sampled every 10 ms.
std::vector<experiments::TruthSample> rigidBodyTruth(const model::PcvpcModel& m, const Vec3& p0,
                                                     const Quat& q0, const Vec3& v_w,
                                                     const Vec3& omega_b, const Vec3& landmark,
                                                     double duration_s) {
  std::vector<experiments::TruthSample> tr;
  const auto& mount = m.mount();
  for (int i = 0; i * 0.01 <= duration_s + 1e-9; ++i) {
    const double t = 0.01 * i;
    experiments::TruthSample s;
    s.utime = 1'000'000 + 10'000 * i;
    s.v_w = v_w;
    s.q_wb = (q0 * model::quatExp(omega_b * t)).normalized();
    s.omega_b = omega_b;
    const Vec3 p = p0 + v_w * t;
    const Vec3 p_c = mount.q_bc.conjugate() * (s.q_wb.conjugate() * (landmark - p) - mount.p_cb_b);
    s.q_cl = model::bearingQuatFromVector(p_c);
    s.d = p_c.norm();
    s.thrust_m_s2 = 9.81;
    s.mission_time_s = t;
    tr.push_back(s);
  }
  return tr;
}

double maxError(const std::vector<Vec2>& a, const std::vector<Vec2>& b) {
  double e = 0;
  for (std::size_t k = 0; k < a.size(); ++k) e = std::max(e, (a[k] - b[k]).norm());
  return e;
}

TEST(VisualPrediction, BothModelsFollowARigidBodyTruthWithTheTrueTwist) {
  const model::PcvpcModel m;
  const auto truth = rigidBodyTruth(m, Vec3(-2, -1, 3), model::fromEulerZyx(0.05, -0.1, 0.12),
                                    Vec3(3, 1, -0.5), Vec3(0.3, -0.2, 0.8), Vec3(6, 0, 3), 1.5);
  experiments::PredictionSetup setup;  // N = 20, dt = 0.05, true twist, exact depth
  experiments::WindowPrediction w;
  ASSERT_TRUE(experiments::predictWindow(truth, 10, 5, setup, m, &w));
  ASSERT_EQ(w.s_true.size(), 21u);
  EXPECT_TRUE(w.finite);
  EXPECT_DOUBLE_EQ(w.mission_time_s, 0.1);
  // The twist is piecewise constant (interval mean): second-order accurate, well below a pixel.
  const double e_b = maxError(w.s_bearing, w.s_true), e_h = maxError(w.s_homogeneous, w.s_true);
  EXPECT_LT(e_b, 2e-4);
  EXPECT_LT(e_h, 2e-4);
  EXPECT_LT(maxError(w.s_bearing, w.s_homogeneous), 1e-6);  // same kinematics, two parametrisations
  EXPECT_LT(maxError(w.sv_bearing, w.sv_true), 2e-4);
  for (std::size_t k = 0; k < w.d_true.size(); ++k) {
    EXPECT_NEAR(w.d_bearing[k], w.d_true[k], 1e-3);
    EXPECT_NEAR(w.d_homogeneous[k], w.d_true[k], 1e-3);
  }
  // Not a trivial pass: the feature really moves over the window.
  EXPECT_GT(w.s_true.back().x() - w.s_true.front().x(), 0.05);  // the feature really moves
}

TEST(VisualPrediction, RelativeDepthAndDistanceErrorsAreEquivalent) {
  const model::PcvpcModel m;
  const auto truth = rigidBodyTruth(m, Vec3(-1, 2, 2.5), model::fromEulerZyx(0.0, 0.0, -0.2),
                                    Vec3(4, -1, 0.3), Vec3(0.0, 0.1, -0.4), Vec3(6, 0, 3), 1.2);
  experiments::PredictionSetup exact, noisy;
  noisy.depth_error = 0.10;
  experiments::WindowPrediction w0, w1;
  ASSERT_TRUE(experiments::predictWindow(truth, 0, 5, exact, m, &w0));
  ASSERT_TRUE(experiments::predictWindow(truth, 0, 5, noisy, m, &w1));
  EXPECT_NEAR(w1.d_bearing[0], 1.1 * w1.d_true[0], 1e-12);
  EXPECT_NEAR(w1.d_homogeneous[0], 1.1 * w1.d_true[0], 1e-12);
  EXPECT_EQ(w1.s_bearing[0], w1.s_true[0]);
  const double e0 = (w0.s_bearing.back() - w0.s_true.back()).norm();
  const double e1 = (w1.s_bearing.back() - w1.s_true.back()).norm();
  EXPECT_GT(e1, 10 * e0);
  EXPECT_GT(e1, 1e-3);
  EXPECT_LT(maxError(w1.s_bearing, w1.s_homogeneous), 1e-6);
}

TEST(VisualPrediction, ModelTwistMatchesAModelConsistentTruth) {
  // Truth generated by the PCVPC model itself (1 ms steps, constant input): the MPC-like body
  // prediction (dt = 0.05) then only adds integration error.
  const model::PcvpcModel m;
  const Vec3 landmark(6, 0, 3), p0(-1, 0.5, 3);
  const Quat q0 = model::fromEulerZyx(0.1, 0.05, -0.05);
  const Vec3 p_c0 =
      m.mount().q_bc.conjugate() * (q0.conjugate() * (landmark - p0) - m.mount().p_cb_b);
  State x = model::packState(Vec3(2, 0.5, 0), q0, model::bearingQuatFromVector(p_c0), p_c0.norm());
  const model::Input u = model::packInput(10.5, Vec3(0.2, -0.1, 0.4));
  std::vector<experiments::TruthSample> truth;
  for (int i = 0; i <= 150; ++i) {
    if (i > 0) {
      for (int j = 0; j < 10; ++j) x = m.step(x, u, 0.001);
    }
    const model::StateView s = model::unpackState(x);
    experiments::TruthSample t;
    t.utime = 2'000'000 + 10'000 * i;
    t.v_w = s.v_w;
    t.q_wb = s.q_wb;
    t.omega_b = u.tail<3>();
    t.q_cl = s.q_cl;
    t.d = s.d;
    t.thrust_m_s2 = u[0];
    t.mission_time_s = 0.01 * i;
    truth.push_back(t);
  }
  experiments::PredictionSetup setup;
  setup.twist = experiments::TwistSource::kModel;
  experiments::WindowPrediction w;
  ASSERT_TRUE(experiments::predictWindow(truth, 20, 5, setup, m, &w));
  EXPECT_LT(maxError(w.s_bearing, w.s_true), 2e-4);
  EXPECT_LT(maxError(w.s_homogeneous, w.s_true), 2e-4);
  EXPECT_LT(maxError(w.sv_bearing, w.sv_true), 2e-4);
  // A wrong thrust makes the model twist drift: the check can fail.
  for (auto& t : truth) t.thrust_m_s2 = 8.0;
  ASSERT_TRUE(experiments::predictWindow(truth, 20, 5, setup, m, &w));
  EXPECT_GT(maxError(w.s_bearing, w.s_true), 5e-3);
}

TEST(VisualPrediction, RejectsUnusableWindows) {
  const model::PcvpcModel m;
  auto truth = rigidBodyTruth(m, Vec3(-2, 0, 3), Quat::Identity(), Vec3(1, 0, 0), Vec3::Zero(),
                              Vec3(6, 0, 3), 1.5);
  experiments::PredictionSetup setup;
  experiments::WindowPrediction w;
  EXPECT_TRUE(experiments::predictWindow(truth, 0, 5, setup, m, &w));
  EXPECT_FALSE(
      experiments::predictWindow(truth, 60, 5, setup, m, &w));  // runs past the end (150 samples)
  EXPECT_FALSE(experiments::predictWindow(truth, 0, 3, setup, m, &w));  // 50 ms is not 3 × 10 ms
  auto gap = truth;
  gap[37].utime += 1000;  // a sample off the grid
  EXPECT_FALSE(experiments::predictWindow(gap, 0, 5, setup, m, &w));
  EXPECT_TRUE(experiments::predictWindow(gap, 40, 5, setup, m, &w));
  auto behind = truth;
  behind[55].q_cl = model::bearingQuatFromVector(Vec3(1, 0, -0.5));  // landmark behind the camera
  EXPECT_FALSE(experiments::predictWindow(behind, 50, 5, setup, m, &w));
}

}  // namespace
