#include "pcvpc/sim/quadrotor.hpp"

#include <algorithm>
#include <cmath>

namespace pcvpc::sim {

// ---------------------------------------------------------------- Mixer

Mixer::Mixer(const VehicleParams& vehicle, const MotorParams& motors)
    : t_min_(motors.min_thrust_n), t_max_(motors.max_thrust_n) {
  const double d = vehicle.arm_length_m / std::sqrt(2.0);
  pos_ = {Vec3(d, -d, 0), Vec3(-d, d, 0), Vec3(d, d, 0), Vec3(-d, -d, 0)};
  spin_ = {1.0, 1.0, -1.0, -1.0};
  for (int i = 0; i < 4; ++i) {
    // r × (0, 0, T) = (y T, -x T, 0); reaction torque -spin k_m T about z.
    alloc_(0, i) = 1.0;
    alloc_(1, i) = pos_[i].y();
    alloc_(2, i) = -pos_[i].x();
    alloc_(3, i) = -spin_[i] * motors.torque_coeff_m;
  }
  alloc_inv_ = alloc_.inverse();
}

Vec4 Mixer::wrench(const Vec4& thrusts_n) const { return alloc_ * thrusts_n; }

Vec4 Mixer::mix(double thrust_n, const Vec3& torque_nm, bool* saturated) const {
  bool sat = false;
  const double range = t_max_ - t_min_;
  Vec4 u_rp = alloc_inv_ * Vec4(0.0, torque_nm.x(), torque_nm.y(), 0.0);
  const Vec4 u_y = alloc_inv_ * Vec4(0.0, 0.0, 0.0, torque_nm.z());
  // 1. Roll/pitch must fit the motor range on their own.
  const double span = u_rp.maxCoeff() - u_rp.minCoeff();
  if (span > range) {
    u_rp *= range / span;
    sat = true;
  }
  // 2. Collective thrust per motor, shifted as little as possible to make room for roll/pitch.
  const double t_want = thrust_n / 4.0;
  const double t_lo = t_min_ - u_rp.minCoeff();
  const double t_hi = t_max_ - u_rp.maxCoeff();
  const double t = std::clamp(t_want, t_lo, std::max(t_lo, t_hi));
  if (std::fabs(t - t_want) > 1e-12) sat = true;
  Vec4 u = Vec4::Constant(t) + u_rp;
  // 3. Yaw: the largest fraction k in [0, 1] that keeps every motor within range.
  double k = 1.0;
  for (int i = 0; i < 4; ++i) {
    if (u_y[i] > 0.0) k = std::min(k, (t_max_ - u[i]) / u_y[i]);
    if (u_y[i] < 0.0) k = std::min(k, (t_min_ - u[i]) / u_y[i]);
  }
  k = std::max(0.0, k);
  if (k < 1.0) sat = true;
  u += k * u_y;
  for (int i = 0; i < 4; ++i) u[i] = std::clamp(u[i], t_min_, t_max_);
  if (saturated) *saturated = sat;
  return u;
}

// ---------------------------------------------------------------- RateController

RateController::RateController(const RateControlParams& params, const Vec3& inertia_kg_m2)
    : p_(params), inertia_(inertia_kg_m2) {}

void RateController::reset() {
  i_term_.setZero();
  domega_f_.setZero();
  first_ = true;
}

Vec3 RateController::update(const Vec3& omega_sp, const Vec3& omega, double dt) {
  const Vec3 e = omega_sp - omega;
  if (first_) {
    prev_omega_ = omega;
    first_ = false;
  }
  // Derivative on the measurement, first-order low-pass (discretised exactly).
  const Vec3 domega = (omega - prev_omega_) / dt;
  prev_omega_ = omega;
  const double alpha_lp = 1.0 - std::exp(-2.0 * M_PI * p_.d_cutoff_hz * dt);
  domega_f_ += alpha_lp * (domega - domega_f_);

  i_term_ += p_.i_1_s2.cwiseProduct(e) * dt;
  i_term_ = i_term_.cwiseMax(-p_.i_limit_rad_s2).cwiseMin(p_.i_limit_rad_s2);

  const Vec3 alpha = p_.p_1_s.cwiseProduct(e) + i_term_ - p_.d.cwiseProduct(domega_f_);
  Vec3 torque = inertia_.cwiseProduct(alpha);
  if (p_.gyroscopic_feedforward) torque += omega.cross(inertia_.cwiseProduct(omega));
  return torque;
}

// ---------------------------------------------------------------- QuadrotorDynamics

QuadrotorDynamics::QuadrotorDynamics(const VehicleParams& vehicle, const MotorParams& motors)
    : vp_(vehicle), mp_(motors), mixer_(vehicle, motors), inertia_(vehicle.inertia_kg_m2) {}

QuadrotorDynamics::StateVec QuadrotorDynamics::pack(const VehicleState& s) {
  StateVec x;
  x.segment<3>(0) = s.p_w;
  x.segment<3>(3) = s.v_w;
  x.segment<4>(6) = model::toWxyz(s.q_wb);
  x.segment<3>(10) = s.omega_b;
  x.segment<4>(13) = s.thrust_n;
  return x;
}

void QuadrotorDynamics::unpack(const StateVec& x, VehicleState* s) {
  s->p_w = x.segment<3>(0);
  s->v_w = x.segment<3>(3);
  s->q_wb = model::fromWxyz(Eigen::Vector4d(x.segment<4>(6)));
  s->omega_b = x.segment<3>(10);
  s->thrust_n = x.segment<4>(13);
}

QuadrotorDynamics::StateVec QuadrotorDynamics::derivative(const StateVec& x, const Vec4& motor_cmd,
                                                          const Vec3& wind_w) const {
  const Vec3 v_w = x.segment<3>(3);
  const Quat q(x[6], x[7], x[8], x[9]);
  const Mat3 R_wb = model::rotationHomogeneous(x.segment<4>(6));  // = R(q) for unit q
  const Vec3 omega = x.segment<3>(10);
  const Vec4 T = x.segment<4>(13);

  const Vec4 w = mixer_.wrench(T);
  // Aerodynamic drag on the air-relative velocity, in B.
  const Vec3 v_air_b = R_wb.transpose() * (v_w - wind_w);
  // Rotor speed relative to hover (∝ sqrt(thrust)); half the max thrust stands in without gravity.
  const double hover = vp_.gravity_mps2 > 0.0 ? vp_.hoverThrustPerMotorN() : 0.5 * mp_.max_thrust_n;
  double rotor_speed = 0.0;
  for (int i = 0; i < 4; ++i) rotor_speed += std::sqrt(std::max(0.0, T[i]) / hover);
  rotor_speed *= 0.25;
  Vec3 f_b = -vp_.body_drag_n_s_m.cwiseProduct(v_air_b);
  f_b.x() -= vp_.rotor_drag_n_s_m * rotor_speed * v_air_b.x();
  f_b.y() -= vp_.rotor_drag_n_s_m * rotor_speed * v_air_b.y();
  f_b.z() += w[0];

  StateVec xd;
  xd.segment<3>(0) = v_w;
  xd.segment<3>(3) = R_wb * f_b / vp_.mass_kg + Vec3(0.0, 0.0, -vp_.gravity_mps2);
  const Quat qd = q * Quat(0.0, omega.x(), omega.y(), omega.z());  // ½ q ⊗ (0, ω)
  xd.segment<4>(6) = 0.5 * model::toWxyz(qd);
  const Vec3 tau(w[1], w[2], w[3]);
  xd.segment<3>(10) = (tau - omega.cross(inertia_.cwiseProduct(omega))).cwiseQuotient(inertia_);
  for (int i = 0; i < 4; ++i) {
    const double tau_m = motor_cmd[i] > T[i] ? mp_.tau_up_s : mp_.tau_down_s;
    xd[13 + i] = (motor_cmd[i] - T[i]) / tau_m;
  }
  return xd;
}

void QuadrotorDynamics::step(VehicleState* s, const Vec4& motor_cmd, double dt,
                             const Vec3& wind_w) const {
  const StateVec x = pack(*s);
  const StateVec k1 = derivative(x, motor_cmd, wind_w);
  const StateVec k2 = derivative(x + 0.5 * dt * k1, motor_cmd, wind_w);
  const StateVec k3 = derivative(x + 0.5 * dt * k2, motor_cmd, wind_w);
  const StateVec k4 = derivative(x + dt * k3, motor_cmd, wind_w);
  StateVec xn = x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  xn.segment<4>(6).normalize();
  const bool on_ground = s->on_ground;
  unpack(xn, s);
  s->on_ground = on_ground;
}

Vec3 QuadrotorDynamics::acceleration(const VehicleState& s, const Vec4& motor_cmd,
                                     const Vec3& wind_w) const {
  if (s.on_ground) return Vec3::Zero();
  return derivative(pack(s), motor_cmd, wind_w).segment<3>(3);
}

QuadrotorDynamics::Contact QuadrotorDynamics::applyGroundContact(VehicleState* s,
                                                                 double* impact_speed) const {
  const double h = vp_.ground_clearance_m;
  if (s->p_w.z() > h) {
    s->on_ground = false;
    return Contact::kAirborne;
  }
  Contact result = Contact::kResting;
  if (!s->on_ground) {
    const double down = std::max(0.0, -s->v_w.z());
    const double tilt_deg = model::tiltDeg(s->q_wb);
    if (impact_speed) *impact_speed = down;
    result = (down > vp_.max_touchdown_speed_mps || tilt_deg > vp_.max_touchdown_tilt_deg)
                 ? Contact::kCrash
                 : Contact::kTouchdown;
  }
  s->p_w.z() = h;
  s->v_w.setZero();
  s->omega_b.setZero();
  s->q_wb = Quat(Eigen::AngleAxisd(model::yawOf(s->q_wb), Vec3::UnitZ()));
  s->on_ground = true;
  return result;
}

double QuadrotorDynamics::energy(const VehicleState& s) const {
  return 0.5 * vp_.mass_kg * s.v_w.squaredNorm() +
         0.5 * s.omega_b.dot(inertia_.cwiseProduct(s.omega_b)) +
         vp_.mass_kg * vp_.gravity_mps2 * s.p_w.z();
}

Vec3 QuadrotorDynamics::angularMomentumW(const VehicleState& s) const {
  return s.q_wb * inertia_.cwiseProduct(s.omega_b);
}

}  // namespace pcvpc::sim
