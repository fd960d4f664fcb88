// Plant invariants and actuator/rate-loop responses against independent oracles: conservation
// laws, RK4's order, the first-order motor law, wrench geometry, and a separately integrated linear
// model of the rate loop.
#include <gtest/gtest.h>

#include <cmath>

#include "pcvpc/sim/quadrotor.hpp"
#include "pcvpc/sim/simulator.hpp"
#include "sim_test_util.hpp"

namespace pcvpc::sim {
namespace {

VehicleParams noDrag(double gravity) {
  VehicleParams v;
  v.body_drag_n_s_m.setZero();
  v.rotor_drag_n_s_m = 0.0;
  v.gravity_mps2 = gravity;
  return v;
}

TEST(Dynamics, FreeBodyConservesEnergyAndAngularMomentum) {
  // Drag, gravity and commands off: a tumbling free body (rotation about no principal axis).
  MotorParams m;
  m.min_thrust_n = 0.0;
  const QuadrotorDynamics dyn(noDrag(0.0), m);
  VehicleState s;
  s.p_w = Vec3(1, 2, 3);
  s.v_w = Vec3(0.5, -1.0, 2.0);
  s.q_wb = Quat(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()));
  s.omega_b = Vec3(1.0, -2.0, 0.7);
  const double e0 = dyn.energy(s);
  const Vec3 l0 = dyn.angularMomentumW(s);
  const double dt = 1e-3;
  double max_norm_err = 0.0;
  for (int k = 0; k < 10000; ++k) {  // 10 s
    dyn.step(&s, Vec4::Zero(), dt, Vec3::Zero());
    max_norm_err = std::max(max_norm_err, std::fabs(s.q_wb.norm() - 1.0));
  }
  EXPECT_LT(std::fabs(dyn.energy(s) - e0) / e0, 1e-6);
  EXPECT_LT((dyn.angularMomentumW(s) - l0).norm() / l0.norm(), 1e-6);
  EXPECT_LT(max_norm_err, 1e-12);
  // Translation is uniform: p(10) = p0 + 10 v0.
  EXPECT_LT((s.p_w - (Vec3(1, 2, 3) + 10.0 * Vec3(0.5, -1.0, 2.0))).norm(), 1e-9);
}

TEST(Dynamics, BallisticFlightConservesEnergyWithGravity) {
  const QuadrotorDynamics dyn(noDrag(9.81), MotorParams());
  VehicleState s;
  s.v_w = Vec3(3.0, 0.0, 8.0);
  s.omega_b = Vec3(0.3, 0.2, -0.4);
  const double e0 = dyn.energy(s);
  for (int k = 0; k < 2000; ++k) dyn.step(&s, Vec4::Zero(), 1e-3, Vec3::Zero());
  EXPECT_LT(std::fabs(dyn.energy(s) - e0) / e0, 1e-9);
  EXPECT_NEAR(s.p_w.z(), 8.0 * 2.0 - 0.5 * 9.81 * 4.0, 1e-9);  // z(t) = v t - g t²/2
}

TEST(Dynamics, Rk4ErrorFallsSixteenfoldWhenStepHalves) {
  // Smooth, fully coupled flight: unequal rotor thrusts rising towards commands (all from below,
  // so one time constant applies), drag on, gravity on, tumbling.
  const QuadrotorDynamics dyn{VehicleParams(), MotorParams()};
  VehicleState s0;
  s0.v_w = Vec3(2.0, -1.0, 0.5);
  s0.q_wb = Quat(Eigen::AngleAxisd(0.4, Vec3(0.3, 1.0, 0.2).normalized()));
  s0.omega_b = Vec3(0.8, -0.5, 1.2);
  s0.thrust_n = Vec4(3.0, 3.5, 3.2, 3.9);
  const Vec4 cmd(4.5, 5.0, 4.0, 5.5);
  const Vec3 wind(1.0, 0.5, 0.0);
  auto integrate = [&](double dt) {
    VehicleState s = s0;
    const int n = static_cast<int>(std::lround(0.4 / dt));
    for (int k = 0; k < n; ++k) dyn.step(&s, cmd, dt, wind);
    return QuadrotorDynamics::pack(s);
  };
  const auto ref = integrate(0.4 / 6400);
  const double e1 = (integrate(0.4 / 50) - ref).norm();   // 8 ms
  const double e2 = (integrate(0.4 / 100) - ref).norm();  // 4 ms
  const double e3 = (integrate(0.4 / 200) - ref).norm();  // 2 ms
  std::printf("RK4 errors %.3e %.3e %.3e, ratios %.2f %.2f\n", e1, e2, e3, e1 / e2, e2 / e3);
  EXPECT_GT(e1 / e2, 13.0);
  EXPECT_LT(e1 / e2, 19.0);
  EXPECT_GT(e2 / e3, 13.0);
  EXPECT_LT(e2 / e3, 19.0);
}

/// Time at which x(t) crosses `level`, linearly interpolated between samples.
double crossingTime(const std::vector<double>& t, const std::vector<double>& x, double level) {
  for (std::size_t i = 1; i < x.size(); ++i) {
    if ((x[i - 1] - level) * (x[i] - level) <= 0.0 && x[i] != x[i - 1]) {
      return t[i - 1] + (level - x[i - 1]) / (x[i] - x[i - 1]) * (t[i] - t[i - 1]);
    }
  }
  return NAN;
}

TEST(Dynamics, MotorStepReaches63PercentAtItsTimeConstantUpAndDown) {
  const MotorParams mp;
  const QuadrotorDynamics dyn(noDrag(0.0), mp);
  for (bool up : {true, false}) {
    VehicleState s;
    const double from = up ? 2.0 : 5.0, to = up ? 5.0 : 2.0;
    s.thrust_n = Vec4::Constant(from);
    const Vec4 cmd = Vec4::Constant(to);
    std::vector<double> t{0.0}, x{from};
    const double dt = 1e-3;  // the simulator's step
    for (int k = 1; k <= 200; ++k) {
      dyn.step(&s, cmd, dt, Vec3::Zero());
      t.push_back(k * dt);
      x.push_back(s.thrust_n[0]);
    }
    const double t63 = crossingTime(t, x, from + (1.0 - std::exp(-1.0)) * (to - from));
    const double tau = up ? mp.tau_up_s : mp.tau_down_s;
    EXPECT_NEAR(t63, tau, 0.01 * tau) << (up ? "up" : "down");
    // Exponential law at 3 tau: 95 % of the change.
    EXPECT_NEAR(x[static_cast<std::size_t>(std::lround(3 * tau / dt))],
                from + (1.0 - std::exp(-3.0)) * (to - from), 0.01);
  }
}

/// The wrench of rotor thrusts from geometry, written independently of the mixer's matrix.
Vec4 wrenchFromGeometry(const Vec4& T, double arm, double km) {
  const double d = arm / std::sqrt(2.0);
  const Vec3 pos[4] = {{d, -d, 0}, {-d, d, 0}, {d, d, 0}, {-d, -d, 0}};
  const double ccw[4] = {1, 1, -1, -1};  // reaction torque -k_m T for CCW rotors
  Vec3 tau = Vec3::Zero();
  for (int i = 0; i < 4; ++i) {
    tau += pos[i].cross(Vec3(0, 0, T[i]));
    tau.z() -= ccw[i] * km * T[i];
  }
  return Vec4(T.sum(), tau.x(), tau.y(), tau.z());
}

TEST(Mixer, ReproducesTheDemandedWrenchWhenUnsaturated) {
  const VehicleParams vp;
  const MotorParams mp;
  const Mixer mix(vp, mp);
  bool sat = true;
  const Vec3 tau(0.3, -0.2, 0.05);
  const Vec4 u = mix.mix(14.0, tau, &sat);
  EXPECT_FALSE(sat);
  const Vec4 w = wrenchFromGeometry(u, vp.arm_length_m, mp.torque_coeff_m);
  EXPECT_NEAR(w[0], 14.0, 1e-12);
  EXPECT_LT((w.tail<3>() - tau).norm(), 1e-12);
  EXPECT_LT((mix.wrench(u) - w).norm(), 1e-12);
}

TEST(Mixer, SaturationKeepsAttitudeAuthorityBeforeThrust) {
  const VehicleParams vp;
  const MotorParams mp;  // [0, 6] N per rotor
  const Mixer mix(vp, mp);
  const double d = vp.arm_length_m / std::sqrt(2.0);
  bool sat = false;

  // 1. High thrust + roll: the roll torque is delivered exactly, the thrust gives way.
  const Vec3 roll(4.0 * d * 1.5, 0.0, 0.0);  // ±1.5 N per rotor
  Vec4 u = mix.mix(4.0 * 5.5, roll, &sat);
  Vec4 w = wrenchFromGeometry(u, vp.arm_length_m, mp.torque_coeff_m);
  EXPECT_TRUE(sat);
  EXPECT_NEAR(w[1], roll.x(), 1e-12);
  EXPECT_NEAR(w[0], 4.0 * (6.0 - 1.5), 1e-9);  // top motors exactly at max
  EXPECT_NEAR(u.maxCoeff(), 6.0, 1e-12);

  // 2. Near-zero thrust + pitch: the thrust is raised to make room.
  const Vec3 pitch(0.0, -4.0 * d * 1.0, 0.0);
  u = mix.mix(0.4, pitch, &sat);
  w = wrenchFromGeometry(u, vp.arm_length_m, mp.torque_coeff_m);
  EXPECT_TRUE(sat);
  EXPECT_NEAR(w[2], pitch.y(), 1e-12);
  EXPECT_NEAR(u.minCoeff(), 0.0, 1e-12);

  // 3. Impossible roll + pitch: scaled to the full motor range, direction kept.
  const Vec3 rp(10.0, 6.0, 0.0);
  u = mix.mix(12.0, rp, &sat);
  w = wrenchFromGeometry(u, vp.arm_length_m, mp.torque_coeff_m);
  EXPECT_TRUE(sat);
  EXPECT_NEAR(w[1] / w[2], rp.x() / rp.y(), 1e-9);
  EXPECT_NEAR(u.maxCoeff() - u.minCoeff(), 6.0, 1e-9);
  EXPECT_GE(u.minCoeff(), 0.0);
  EXPECT_LE(u.maxCoeff(), 6.0);

  // 4. Yaw gives way first: roll delivered, yaw reduced, thrust kept.
  const Vec3 roll_yaw(4.0 * d * 1.0, 0.0, 1.0);
  u = mix.mix(4.0 * 3.0, roll_yaw, &sat);
  w = wrenchFromGeometry(u, vp.arm_length_m, mp.torque_coeff_m);
  EXPECT_TRUE(sat);
  EXPECT_NEAR(w[1], roll_yaw.x(), 1e-12);
  EXPECT_NEAR(w[0], 12.0, 1e-9);
  EXPECT_GT(w[3], 0.0);
  EXPECT_LT(w[3], 1.0);
  EXPECT_TRUE((u.array() >= -1e-12).all() && (u.array() <= 6.0 + 1e-12).all());
}

// Why the controller holds collective thrust back (ocp.thrust_reserve_m_s2): at c_max every rotor
// is at its limit and no yaw torque is left; at c_max − r the rotor pairs can split the deficit
// m r, so the yaw torque k_m m r is delivered with the collective kept.
TEST(Mixer, YawAuthorityAtTheThrustLimitIsTheReserveHeldBack) {
  const VehicleParams vp;
  const MotorParams mp;  // [0, 6] N per rotor: c_max = 4 · 6 / 1.5 = 16 m/s²
  const Mixer mix(vp, mp);
  const double c_max = 4.0 * mp.max_thrust_n / vp.mass_kg;
  const Vec3 yaw(0.0, 0.0, 1.0);  // more yaw torque than a collective near c_max leaves room for
  bool sat = false;

  Vec4 w = wrenchFromGeometry(mix.mix(vp.mass_kg * c_max, yaw, &sat), vp.arm_length_m,
                              mp.torque_coeff_m);
  EXPECT_TRUE(sat);
  EXPECT_NEAR(w[0], vp.mass_kg * c_max, 1e-9);
  EXPECT_NEAR(w[3], 0.0, 1e-9);

  const double reserve = 0.8;  // the controller's default [m/s²]
  w = wrenchFromGeometry(mix.mix(vp.mass_kg * (c_max - reserve), yaw, &sat), vp.arm_length_m,
                         mp.torque_coeff_m);
  EXPECT_TRUE(sat);
  EXPECT_NEAR(w[0], vp.mass_kg * (c_max - reserve), 1e-9);
  EXPECT_NEAR(w[3], mp.torque_coeff_m * vp.mass_kg * reserve, 1e-9);  // 0.072 N m
}

/// Linear model of one roll axis (the oracle): α = P e + I ∫e − D ḟ (ḟ: low-passed ω̇), torque
/// command J α; half the rotors respond with τ_up and half with τ_down, so the delivered torque is
/// the mean of two first-order lags. Integrated with small explicit Euler steps.
std::vector<double> linearRollResponse(const RateControlParams& rc, const MotorParams& mp, double J,
                                       double step, const std::vector<double>& times) {
  double w = 0, integ = 0, df = 0, x_up = 0, x_dn = 0, wdot = 0;
  const double h = 1e-6;
  std::vector<double> out;
  double t = 0;
  std::size_t next = 0;
  const double wc = 2.0 * M_PI * rc.d_cutoff_hz;
  while (next < times.size()) {
    if (t >= times[next] - 1e-12) {
      out.push_back(w);
      ++next;
      continue;
    }
    const double e = step - w;
    const double alpha = rc.p_1_s.x() * e + integ - rc.d.x() * df;
    const double tau_cmd = J * alpha;
    const double tau = 0.5 * (x_up + x_dn);
    wdot = tau / J;
    integ += h * rc.i_1_s2.x() * e;
    df += h * wc * (wdot - df);
    x_up += h * (tau_cmd - x_up) / mp.tau_up_s;
    x_dn += h * (tau_cmd - x_dn) / mp.tau_down_s;
    w += h * wdot;
    t += h;
  }
  return out;
}

TEST(RateLoop, TracksTwoRadPerSecondStepWithTheConfiguredDynamics) {
  SimParams p = test::quietParams();
  Scenario sc = test::hoverScenario(5.0);
  sc.initial.p_w.z() = 20.0;
  sc.bounds.max_tilt_deg = 179.0;
  Simulator sim(p, sc, test::kStart);
  sim.setCameraEnabled(false);
  transport::RecordingPublisher out;
  std::vector<double> t, w;
  std::int64_t cmd_t = test::kStart;
  const double g = p.vehicle.gravity_mps2;
  for (int k = 1; k <= 600; ++k) {
    if (k % 50 == 1)
      sim.applyControl(test::command(cmd_t += 50000, g, Vec3(2.0, 0, 0)), sim.nowUtime());
    sim.advanceTo(test::kStart + k * 1000, out);
    t.push_back(k * 1e-3);
    w.push_back(sim.state().omega_b.x());
  }
  const std::vector<double> oracle =
      linearRollResponse(p.rate_control, p.motors, p.vehicle.inertia_kg_m2.x(), 2.0, t);
  const double t63 = crossingTime(t, w, 2.0 * (1.0 - std::exp(-1.0)));
  std::vector<double> t_or(t);
  const double t63_oracle = crossingTime(t_or, oracle, 2.0 * (1.0 - std::exp(-1.0)));
  std::printf("rate step: t63 = %.4f s (linear model %.4f s, 1/P = %.4f s)\n", t63, t63_oracle,
              1.0 / p.rate_control.p_1_s.x());
  EXPECT_NEAR(t63, t63_oracle, 0.05 * t63_oracle);
  // The ideal (lag-free) P loop has t63 = 1/P; motor lag and D only slow it a little.
  EXPECT_GT(t63, 1.0 / p.rate_control.p_1_s.x());
  EXPECT_LT(t63, 1.0 / p.rate_control.p_1_s.x() + 2.0 * p.motors.tau_down_s);
  double max_dev = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    max_dev = std::max(max_dev, std::fabs(w[i] - oracle[i]));
  EXPECT_LT(max_dev, 0.06);          // 3 % of the step
  EXPECT_NEAR(w.back(), 2.0, 0.05);  // within 2.5 % after 0.6 s (PI tail, as the linear model)
  // No cross-coupling into pitch and yaw.
  EXPECT_LT(std::fabs(sim.state().omega_b.y()) + std::fabs(sim.state().omega_b.z()), 1e-6);
}

TEST(Hover, HoldsWithinOneCentimetreOverTenSecondsOnHoverCommands) {
  SimParams p = test::quietParams();
  Simulator sim(p, test::hoverScenario(), test::kStart);
  sim.setCameraEnabled(false);
  transport::RecordingPublisher out;
  const Vec3 p0 = sim.state().p_w;
  std::int64_t cmd_t = test::kStart;
  double max_dev = 0;
  test::run(sim, 10.0, out, [&](std::int64_t now) {
    if ((now - test::kStart) % 50000 == 0) {  // 20 Hz playback
      ASSERT_TRUE(sim.applyControl(
          test::command(cmd_t += 50000, p.vehicle.gravity_mps2, Vec3::Zero()), now));
    }
    max_dev = std::max(max_dev, (sim.state().p_w - p0).norm());
  });
  EXPECT_EQ(sim.commandMode(), Simulator::CommandMode::kCommand);
  EXPECT_LT(max_dev, 0.01);
  EXPECT_LT(sim.state().v_w.norm(), 1e-3);
}

TEST(Hover, HoldsBeforeTheFirstCommand) {
  Simulator sim(test::quietParams(), test::hoverScenario(), test::kStart);
  sim.setCameraEnabled(false);
  transport::RecordingPublisher out;
  const Vec3 p0 = sim.state().p_w;
  test::run(sim, 10.0, out, nullptr, 10000);
  EXPECT_EQ(sim.commandMode(), Simulator::CommandMode::kHoverHold);
  EXPECT_LT((sim.state().p_w - p0).norm(), 0.01);
}

TEST(GroundContact, SlowLandingRestsAndHardImpactFails) {
  for (double c : {9.81 - 0.4, 0.0}) {
    Scenario sc = test::hoverScenario(6.0);
    sc.initial.p_w.z() = 1.0;
    sc.bounds.min_altitude_m = 0.0;  // let it reach the ground
    Simulator sim(test::quietParams(), sc, test::kStart);
    sim.setCameraEnabled(false);
    transport::RecordingPublisher out;
    std::int64_t cmd_t = test::kStart;
    test::run(sim, 5.0, out, [&](std::int64_t now) {
      if ((now - test::kStart) % 50000 == 0)
        sim.applyControl(test::command(cmd_t += 50000, c, Vec3::Zero()), now);
    });
    const auto st = sim.status();
    if (c > 0) {  // touchdown at sqrt(2 · 0.4 · 0.9) = 0.85 m/s: rests
      EXPECT_EQ(st.state, +sim_status_t::STATE_RUNNING) << st.reason;
      EXPECT_TRUE(sim.state().on_ground);
      EXPECT_NEAR(sim.state().p_w.z(), sim.params().vehicle.ground_clearance_m, 1e-12);
      EXPECT_EQ(sim.state().v_w.norm(), 0.0);
    } else {  // free fall from 0.9 m: 4.2 m/s
      EXPECT_EQ(st.state, +sim_status_t::STATE_FAILED);
      EXPECT_NE(st.reason.find("crash"), std::string::npos) << st.reason;
      EXPECT_TRUE(sim.done());
    }
  }
}

}  // namespace
}  // namespace pcvpc::sim
