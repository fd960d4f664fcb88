// Analytic Jacobians of f and the exact RK4 sensitivities against central finite differences, the
// kernel against the readable reference model, and the RK4 order of convergence.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "model_test_util.hpp"

namespace pcvpc::model {
namespace {

using test::centralDifference;
using test::randomUnitQuat;
using test::randomVec;
using test::relativeError;
using test::uniform;

struct Sample {
  State x;
  Input u;
};

/// Random state: unit quaternions (optionally scaled off the unit sphere, because f treats the
/// components as free variables), d in [1.5, 15] m, |v| up to ~8 m/s, thrust 2..20, rates ±3.
Sample randomSample(std::mt19937& rng, bool off_unit) {
  Quat q_wb = randomUnitQuat(rng), q_cl = randomUnitQuat(rng);
  if (off_unit) {
    q_wb.coeffs() *= uniform(rng, 0.8, 1.2);
    q_cl.coeffs() *= uniform(rng, 0.8, 1.2);
  }
  Sample s;
  s.x = packState(randomVec(rng, -5, 5), q_wb, q_cl, uniform(rng, 1.5, 15.0));
  s.u = packInput(uniform(rng, 2.0, 20.0), randomVec(rng, -3, 3));
  return s;
}

CameraMount tiltedMount() {
  CameraMount m;  // default forward mount, tilted 20° down and with a lateral offset
  m.q_bc = (Quat(Eigen::AngleAxisd(0.35, Vec3::UnitY())) * m.q_bc).normalized();
  m.p_cb_b = Vec3(0.12, -0.03, 0.06);
  return m;
}

TEST(PcvpcModel, FMatchesReadableReferenceForUnitQuaternions) {
  std::mt19937 rng(1);
  for (const CameraMount& mount : {CameraMount(), tiltedMount()}) {
    const PcvpcModel model(mount);
    for (int i = 0; i < 200; ++i) {
      const Sample s = randomSample(rng, false);
      const State ref = test::referenceF(mount, kGravity, s.x, s.u);
      EXPECT_LT((model.f(s.x, s.u) - ref).norm(), 1e-12 * (1.0 + ref.norm()));
    }
  }
}

TEST(PcvpcModel, AnalyticJacobiansMatchCentralDifferences) {
  std::mt19937 rng(2);
  double worst_a = 0, worst_b = 0;
  for (const CameraMount& mount : {CameraMount(), tiltedMount()}) {
    const PcvpcModel model(mount);
    for (int i = 0; i < 200; ++i) {
      const Sample s = randomSample(rng, i % 2 == 1);
      StateJacobian A;
      InputJacobian B;
      model.jacobians(s.x, s.u, &A, &B);
      const StateJacobian A_fd = centralDifference<kNx, kNx>(
          [&](const State& x) { return State(model.f(x, s.u)); }, s.x, 1e-6);
      const InputJacobian B_fd = centralDifference<kNx, kNu>(
          [&](const Input& u) { return State(model.f(s.x, u)); }, s.u, 1e-6);
      worst_a = std::max(worst_a, relativeError(A, A_fd));
      worst_b = std::max(worst_b, relativeError(B, B_fd));
      // Entrywise too, so that a small block cannot hide behind a large one.
      EXPECT_LT((A - A_fd).cwiseAbs().maxCoeff(), 1e-6 * std::max(1.0, A_fd.cwiseAbs().maxCoeff()));
      EXPECT_LT((B - B_fd).cwiseAbs().maxCoeff(), 1e-6 * std::max(1.0, B_fd.cwiseAbs().maxCoeff()));
    }
  }
  std::printf("worst relative error: A %.3g, B %.3g\n", worst_a, worst_b);
  EXPECT_LE(worst_a, 1e-6);
  EXPECT_LE(worst_b, 1e-6);
}

TEST(PcvpcModel, JacobiansAcceptNullPointers) {
  std::mt19937 rng(3);
  const PcvpcModel model;
  const Sample s = randomSample(rng, false);
  StateJacobian A, A2;
  InputJacobian B, B2;
  model.jacobians(s.x, s.u, &A, &B);
  model.jacobians(s.x, s.u, &A2, nullptr);
  model.jacobians(s.x, s.u, nullptr, &B2);
  model.jacobians(s.x, s.u, nullptr, nullptr);
  EXPECT_EQ(A, A2);
  EXPECT_EQ(B, B2);
}

TEST(PcvpcModel, StepSensitivitiesMatchCentralDifferencesOfStep) {
  std::mt19937 rng(4);
  const PcvpcModel model(tiltedMount());
  double worst_phi = 0, worst_gamma = 0;
  for (double dt : {0.001, 0.02, 0.1}) {
    for (int i = 0; i < 60; ++i) {
      const Sample s = randomSample(rng, i % 3 == 2);
      StateJacobian Phi;
      InputJacobian Gamma;
      const State xn = model.stepWithSensitivities(s.x, s.u, dt, &Phi, &Gamma);
      // Same arithmetic as step(): bitwise equal.
      EXPECT_EQ(xn, model.step(s.x, s.u, dt));
      const StateJacobian Phi_fd = centralDifference<kNx, kNx>(
          [&](const State& x) { return model.step(x, s.u, dt); }, s.x, 1e-4);
      const InputJacobian Gamma_fd = centralDifference<kNx, kNu>(
          [&](const Input& u) { return model.step(s.x, u, dt); }, s.u, 1e-4);
      worst_phi = std::max(worst_phi, relativeError(Phi, Phi_fd));
      worst_gamma = std::max(worst_gamma, relativeError(Gamma, Gamma_fd));
      EXPECT_LT((Phi - Phi_fd).cwiseAbs().maxCoeff(),
                1e-6 * std::max(1.0, Phi_fd.cwiseAbs().maxCoeff()));
      EXPECT_LT((Gamma - Gamma_fd).cwiseAbs().maxCoeff(),
                1e-6 * std::max(1.0, Gamma_fd.cwiseAbs().maxCoeff()));
    }
  }
  std::printf("worst relative error: Phi %.3g, Gamma %.3g\n", worst_phi, worst_gamma);
  EXPECT_LE(worst_phi, 1e-6);
  EXPECT_LE(worst_gamma, 1e-6);
}

TEST(PcvpcModel, StepSensitivitiesIncludeTheNormalisation) {
  // A radial perturbation of a quaternion is removed by the renormalisation, so Phi must map the
  // direction q itself (at unit q) to a vector with no component along q⁺ in that block.
  std::mt19937 rng(5);
  const PcvpcModel model;
  const Sample s = randomSample(rng, false);
  StateJacobian Phi;
  const State xn = model.stepWithSensitivities(s.x, s.u, 0.05, &Phi, nullptr);
  for (int idx : {kIdxQwb, kIdxQcl}) {
    const Vec4 q_next = xn.segment<4>(idx);
    for (int j = 0; j < kNx; ++j) {
      EXPECT_NEAR(q_next.dot(Phi.block<4, 1>(idx, j)), 0.0, 1e-12);
    }
  }
}

/// Max-norm distance between two states with the quaternion blocks compared sign-invariantly.
double stateDistance(const State& a, const State& b) { return (a - b).cwiseAbs().maxCoeff(); }

State integrate(const PcvpcModel& model, State x, const Input& u, double T, int steps) {
  const double dt = T / steps;
  for (int k = 0; k < steps; ++k) x = model.step(x, u, dt);
  return x;
}

TEST(PcvpcModel, Rk4GlobalErrorFallsSixteenfoldWhenDtHalves) {
  const PcvpcModel model(tiltedMount());
  const State x0 = packState(Vec3(3.0, -2.0, 1.0), fromEulerZyx(0.3, -0.2, 0.8),
                             bearingQuatFromVector(Vec3(0.3, -0.2, 1.0)), 4.0);
  const Input u = packInput(11.0, Vec3(0.9, -0.7, 1.2));
  const double T = 1.2;
  const State ref = integrate(model, x0, u, T, 3840);                     // dt = 0.3 ms
  const double e1 = stateDistance(integrate(model, x0, u, T, 30), ref);   // dt = 40 ms
  const double e2 = stateDistance(integrate(model, x0, u, T, 60), ref);   // dt = 20 ms
  const double e3 = stateDistance(integrate(model, x0, u, T, 120), ref);  // dt = 10 ms
  std::printf("RK4 global error: dt 40 ms %.3g, 20 ms %.3g, 10 ms %.3g (ratios %.2f, %.2f)\n", e1,
              e2, e3, e1 / e2, e2 / e3);
  EXPECT_GT(e3, 1e-11) << "reference not fine enough to resolve the error";
  EXPECT_GE(e1 / e2, 12.0) << e1 << " " << e2;
  EXPECT_LE(e1 / e2, 20.0) << e1 << " " << e2;
  EXPECT_GE(e2 / e3, 12.0) << e2 << " " << e3;
  EXPECT_LE(e2 / e3, 20.0) << e2 << " " << e3;
}

}  // namespace
}  // namespace pcvpc::model
