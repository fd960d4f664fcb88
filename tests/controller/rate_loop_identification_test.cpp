// The OCP's rate-loop lag (OcpParams::rate_lag_s) against the simulated autopilot it stands for:
// the body-rate step response of the sim's PID + mixer + motor lag + rigid body, from hover, fitted
// by a first-order lag per axis.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "pcvpc/controller/controller_params.hpp"
#include "pcvpc/sim/quadrotor.hpp"
#include "pcvpc/sim/sim_params.hpp"

namespace pcvpc {
namespace {

using model::Vec3;

constexpr double kDt = 1e-3;   // the sim's physics step [s]
constexpr int kSamples = 600;  // 0.6 s of response

/// ω_axis(t) / amplitude after a rate set-point step from hover, sampled every kDt.
std::vector<double> stepResponse(int axis, double amplitude) {
  const sim::SimParams p;
  const sim::QuadrotorDynamics dyn(p.vehicle, p.motors);
  sim::RateController rate(p.rate_control, p.vehicle.inertia_kg_m2);
  sim::VehicleState s;
  s.p_w = Vec3(0, 0, 10);
  s.thrust_n.setConstant(p.vehicle.mass_kg * p.vehicle.gravity_mps2 / 4);
  Vec3 sp = Vec3::Zero();
  sp[axis] = amplitude;
  std::vector<double> w;
  for (int k = 0; k < kSamples; ++k) {
    const Vec3 torque = rate.update(sp, s.omega_b, kDt);
    const sim::Vec4 cmd = dyn.mixer().mix(p.vehicle.mass_kg * p.vehicle.gravity_mps2, torque);
    dyn.step(&s, cmd, kDt, Vec3::Zero());
    w.push_back(s.omega_b[axis] / amplitude);
  }
  return w;
}

/// RMS difference between a normalised response and the first-order step 1 − exp(−t/τ)
/// (τ = 0: the instant step the paper's model assumes).
double rmsToFirstOrder(const std::vector<double>& w, double tau) {
  double e2 = 0;
  for (int k = 0; k < kSamples; ++k) {
    const double t = (k + 1) * kDt;
    const double y = tau > 0 ? 1.0 - std::exp(-t / tau) : 1.0;
    e2 += (w[k] - y) * (w[k] - y);
  }
  return std::sqrt(e2 / kSamples);
}

/// Least-squares τ by golden-section search on [1 ms, 0.5 s].
double fitTau(const std::vector<double>& w) {
  double a = 1e-3, b = 0.5;
  const double r = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int i = 0; i < 80; ++i) {
    const double c = b - r * (b - a), d = a + r * (b - a);
    if (rmsToFirstOrder(w, c) < rmsToFirstOrder(w, d)) {
      b = d;
    } else {
      a = c;
    }
  }
  return 0.5 * (a + b);
}

TEST(RateLoopIdentification, ConfiguredLagIsTheLeastSquaresFitOfTheAutopilotStep) {
  const Vec3 tau = controller::OcpParams().rate_lag_s;
  // Small steps: the yaw torque is the mixer's last priority and saturates above ~1 rad/s.
  const double amplitude[3] = {1.0, 1.0, 0.5};
  for (int axis = 0; axis < 3; ++axis) {
    const std::vector<double> w = stepResponse(axis, amplitude[axis]);
    const double fit = fitTau(w);
    EXPECT_NEAR(fit, tau[axis], 0.1 * tau[axis]) << "axis " << axis;
    const double rms = rmsToFirstOrder(w, tau[axis]);
    EXPECT_LT(rms, 0.07) << "axis " << axis;  // 0.055 roll/pitch, 0.057 yaw measured
    // The lag is worth modelling: the instant model is several times further off.
    EXPECT_GT(rmsToFirstOrder(w, 0.0), 3.0 * rms) << "axis " << axis;
  }
}

TEST(RateLoopIdentification, RollAndPitchLagHoldsUpToTheRateBound) {
  // The OCP bounds roll/pitch rate commands at omega_max_rad_s (3 rad/s): a full-bound step still
  // fits the same lag within 15 %.
  const controller::OcpParams ocp;
  for (int axis = 0; axis < 2; ++axis) {
    const double fit = fitTau(stepResponse(axis, ocp.omega_max_rad_s[axis]));
    EXPECT_NEAR(fit, ocp.rate_lag_s[axis], 0.15 * ocp.rate_lag_s[axis]) << "axis " << axis;
  }
}

}  // namespace
}  // namespace pcvpc
