#include "pcvpc/sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "pcvpc/heading_t.hpp"
#include "pcvpc/image_t.hpp"
#include "pcvpc/imu_t.hpp"
#include "pcvpc/model/bearing.hpp"
#include "pcvpc/params/params.hpp"
#include "pcvpc/sim/truth_channel.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/velocity_t.hpp"

namespace pcvpc::sim {

namespace {

std::string fmt(const char* f, double a, double b = 0.0) {
  char buf[160];
  std::snprintf(buf, sizeof(buf), f, a, b);
  return buf;
}

double wrapPi(double a) {
  a = std::remainder(a, 2.0 * M_PI);  // [-pi, pi]
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

ImuErrorModel::Params imuParams(const SensorParams& s) {
  ImuErrorModel::Params p;
  const double on = s.noise_enabled ? 1.0 : 0.0;
  p.rate_hz = s.imu_hz;
  p.gyro_noise_density = on * s.gyro_noise_density_rad_s_sqrt_hz;
  p.gyro_random_walk = on * s.gyro_random_walk_rad_s2_sqrt_hz;
  p.gyro_turn_on_sigma = on * s.gyro_turn_on_bias_sigma_rad_s;
  p.accel_noise_density = on * s.accel_noise_density_m_s2_sqrt_hz;
  p.accel_random_walk = on * s.accel_random_walk_m_s3_sqrt_hz;
  p.accel_turn_on_sigma = on * s.accel_turn_on_bias_sigma_m_s2;
  return p;
}

}  // namespace

void Simulator::Schedule::init(std::int64_t start, double rate) {
  rate_hz = rate;
  k = 1;
  next = start + std::llround(1e6 / rate_hz);
}

void Simulator::Schedule::advance(std::int64_t start) {
  ++k;
  next = start + std::llround(static_cast<double>(k) * 1e6 / rate_hz);
}

std::vector<SceneObject> sceneObjects(const Scenario& scenario, SceneRenderer& renderer) {
  if (scenario.landmarks.empty()) {
    return {renderer.landmarkObject(scenario.landmark.p_w, scenario.landmark.q_wl)};
  }
  std::vector<SceneObject> scene;
  for (std::size_t li = 0; li < scenario.landmarks.size(); ++li) {
    const Landmark& l = scenario.landmarks[li];
    if (l.has_gate) {
      SceneObject gate;
      gate.p_w = l.p_w;
      gate.q_w = l.q_wl;
      gate.gate_inner_m = l.gate.inner_m;
      gate.gate_outer_m = l.gate.outer_m;
      scene.push_back(gate);
    }
    for (std::size_t i = 0; i < l.tags.size(); ++i) {
      const LandmarkPose pose = l.tagPose(i);
      SceneObject tag;
      tag.p_w = pose.p_w;
      tag.q_w = pose.q_wl;
      tag.tag_id = l.tags[i].id;
      tag.tag_size_m = l.tags[i].size_m;
      try {
        renderer.loadTag(tag.tag_id);  // an id outside the family fails here, not mid-flight
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument("key 'landmarks[" + std::to_string(li) + "].tags[" +
                                    std::to_string(i) + "].id': " + e.what());
      }
      scene.push_back(tag);
    }
  }
  return scene;
}

Simulator::Simulator(const SimParams& params, const Scenario& scenario, std::int64_t start_utime)
    : params_(pcvpc::params::validated(params)),  // experiments build SimParams in code
      scenario_(scenario),
      dyn_(params.vehicle, params.motors),
      rate_(params.rate_control, params.vehicle.inertia_kg_m2),
      renderer_(std::make_unique<SceneRenderer>(params.camera, params.render)),
      start_utime_(start_utime),
      phys_utime_(start_utime),
      now_utime_(start_utime),
      dt_us_(params.physicsPeriodUs()),
      dt_s_(1e-6 * static_cast<double>(params.physicsPeriodUs())),
      run_state_(sim_status_t::STATE_RUNNING),
      imu_err_(imuParams(params.sensors),
               streamSeed(static_cast<std::uint64_t>(scenario.seed), kStreamImu)),
      vel_rng_(streamSeed(static_cast<std::uint64_t>(scenario.seed), kStreamVelocity)),
      head_rng_(streamSeed(static_cast<std::uint64_t>(scenario.seed), kStreamHeading)),
      cam_rng_(streamSeed(static_cast<std::uint64_t>(scenario.seed), kStreamCamera)) {
  if (params_.physics_hz <= 0 || 1000000 % params_.physics_hz != 0) {
    throw std::invalid_argument("Simulator: 1e6 / physics_hz must be an integer");
  }
  scene_ = sceneObjects(scenario_, *renderer_);
  target_tag_size_m_ =
      scenario_.landmarks.empty() ? params_.render.tag_size_m : scenario_.tagList().front().second;
  state_.p_w = scenario_.initial.p_w;
  state_.v_w = scenario_.initial.v_w;
  state_.q_wb = scenario_.initial.q_wb.normalized();
  state_.omega_b = scenario_.initial.omega_b;
  const double hover = std::clamp(params_.vehicle.hoverThrustPerMotorN(),
                                  params_.motors.min_thrust_n, params_.motors.max_thrust_n);
  state_.thrust_n = Vec4::Constant(hover);
  motor_cmd_ = state_.thrust_n;
  if (state_.p_w.z() <= params_.vehicle.ground_clearance_m) dyn_.applyGroundContact(&state_);

  const SensorParams& s = params_.sensors;
  imu_s_.init(start_utime_, s.imu_hz);
  vel_s_.init(start_utime_, s.velocity_hz);
  head_s_.init(start_utime_, s.heading_hz);
  cam_s_.init(start_utime_, s.camera_hz);
  truth_s_.init(start_utime_, s.truth_hz);
  status_s_.init(start_utime_, s.status_hz);
  health_s_.init(start_utime_, 1.0);
}

Simulator::~Simulator() = default;
Simulator::Simulator(Simulator&&) noexcept = default;
Simulator& Simulator::operator=(Simulator&&) noexcept = default;

// ---------------------------------------------------------------- commands

bool Simulator::receiveControl(const void* data, int size, std::int64_t now_utime) {
  transport::InputCounters decoded;  // its `received` is applyControl's to count
  const auto m = transport::decodeChecked<control_cmd_t>(data, size, now_utime, &decoded);
  if (!m) {
    counters_ += decoded;
    return false;
  }
  return applyControl(*m, now_utime);
}

bool Simulator::applyControl(const control_cmd_t& cmd, std::int64_t now_utime) {
  if (!transport::allFinite(cmd)) {
    ++counters_.dropped_nonfinite;
    return false;
  }
  const CommandParams& p = params_.command;
  const bool mode_ok = cmd.mode >= control_cmd_t::MODE_MPC && cmd.mode <= control_cmd_t::MODE_IDLE;
  // IDLE and FAILSAFE commands only name a mode: their thrust and rates are advisory, ignored.
  const bool follows =
      cmd.mode == control_cmd_t::MODE_MPC || cmd.mode == control_cmd_t::MODE_PLAN_HOLD;
  bool ok = mode_ok;
  if (follows) {
    ok = ok && cmd.thrust >= p.thrust_min_mps2 && cmd.thrust <= p.thrust_max_mps2;
    for (int i = 0; i < 3; ++i) ok = ok && std::fabs(cmd.omega_b[i]) <= p.rate_max_rad_s;
  }
  if (!ok) {
    ++counters_.dropped_invalid;
    return false;
  }
  if (!cmd_gate_.accept(cmd.utime)) {
    ++counters_.dropped_order;
    return false;
  }
  ++counters_.received;
  have_command_ = true;
  last_rx_utime_ = now_utime;
  if (cmd.mode == control_cmd_t::MODE_FAILSAFE) {
    // Repeated FAILSAFE commands keep the failsafe that runs (its hover timer is not restarted).
    enterFailsafe(FailsafeCause::kCommanded, now_utime);
    return true;
  }
  if (mode_ == CommandMode::kFailsafe) ++failsafe_exits_;
  if (cmd.mode == control_cmd_t::MODE_IDLE) {
    mode_ = CommandMode::kHoverHold;
  } else {
    cmd_thrust_ = cmd.thrust;
    cmd_omega_ = Vec3(cmd.omega_b[0], cmd.omega_b[1], cmd.omega_b[2]);
    mode_ = CommandMode::kCommand;
  }
  return true;
}

void Simulator::enterFailsafe(FailsafeCause cause, std::int64_t utime) {
  if (mode_ == CommandMode::kFailsafe) return;
  mode_ = CommandMode::kFailsafe;
  failsafe_cause_ = cause;
  failsafe_start_ = utime;
  ++failsafe_entries_;
}

void Simulator::hoverSetpoint(double vz_sp, Vec3* omega_sp, double* c) const {
  const Quat& q = state_.q_wb;
  const Quat q_level(Eigen::AngleAxisd(model::yawOf(q), Vec3::UnitZ()));
  // Rotation from the body to the level attitude, in B.
  *omega_sp = params_.command.attitude_gain_1_s * model::quatErrorVector(q_level, q);
  const double g = params_.vehicle.gravity_mps2;
  const double cos_tilt = std::max(0.3, (q * Vec3::UnitZ()).z());
  const double a = g + params_.command.vertical_speed_gain_1_s * (vz_sp - state_.v_w.z());
  *c = std::clamp(a / cos_tilt, 0.0, 2.0 * g);
}

void Simulator::setpoint(Vec3* omega_sp, double* c) const {
  switch (mode_) {
    case CommandMode::kCommand:
      *omega_sp = cmd_omega_;
      *c = cmd_thrust_;
      return;
    case CommandMode::kHoverHold:
      hoverSetpoint(0.0, omega_sp, c);
      return;
    case CommandMode::kFailsafe: {
      const double t = static_cast<double>(phys_utime_ - failsafe_start_) / 1e6;
      const double vz =
          t < params_.command.failsafe_hover_s ? 0.0 : -params_.command.failsafe_descent_mps;
      hoverSetpoint(vz, omega_sp, c);
      return;
    }
  }
}

// ---------------------------------------------------------------- physics

void Simulator::stepPhysics() {
  if (have_command_ && mode_ != CommandMode::kFailsafe &&
      phys_utime_ - last_rx_utime_ > std::llround(params_.command.timeout_s * 1e6)) {
    enterFailsafe(FailsafeCause::kTimeout, phys_utime_);
  }
  Vec3 omega_sp;
  double c;
  setpoint(&omega_sp, &c);
  if (state_.on_ground) rate_.reset();  // no integrator wind-up while resting
  const Vec3 torque = rate_.update(omega_sp, state_.omega_b, dt_s_);
  motor_cmd_ = dyn_.mixer().mix(params_.vehicle.mass_kg * c, torque);
  dyn_.step(&state_, motor_cmd_, dt_s_, scenario_.wind_w);
  double impact = 0.0;
  const double up_z = (state_.q_wb * Vec3::UnitZ()).z();  // before contact levels the body
  const auto contact = dyn_.applyGroundContact(&state_, &impact);
  phys_utime_ += dt_us_;
  if (contact == QuadrotorDynamics::Contact::kTouchdown ||
      contact == QuadrotorDynamics::Contact::kCrash) {
    touchdown_ =
        Touchdown{phys_utime_, impact, std::acos(std::clamp(up_z, -1.0, 1.0)) * 180.0 / M_PI,
                  contact == QuadrotorDynamics::Contact::kCrash};
  }
  if (contact == QuadrotorDynamics::Contact::kCrash) {
    fail(fmt("crash: ground impact at %.2f m/s", impact));
  }
  checkBounds();
  if (!done_ && elapsedS() >= scenario_.duration_s - 1e-9) finish("duration elapsed");
}

void Simulator::checkBounds() {
  const VehicleState& s = state_;
  if (!s.p_w.allFinite() || !s.v_w.allFinite() || !s.q_wb.coeffs().allFinite() ||
      !s.omega_b.allFinite()) {
    fail("non-finite state");
    done_ = true;  // nothing sensible can follow
    return;
  }
  const FailureBounds& b = scenario_.bounds;
  if (b.min_altitude_m > 0.0 && s.p_w.z() < b.min_altitude_m) {
    fail(fmt("altitude %.3f m below min_altitude_m %.3f", s.p_w.z(), b.min_altitude_m));
  }
  const double dist = (s.p_w - scenario_.landmark.p_w).norm();
  if (dist > b.max_distance_m) {
    fail(fmt("distance to landmark %.2f m above max_distance_m %.2f", dist, b.max_distance_m));
  }
  const double tilt_deg =
      std::acos(std::clamp((s.q_wb * Vec3::UnitZ()).z(), -1.0, 1.0)) * 180.0 / M_PI;
  if (tilt_deg > b.max_tilt_deg) {
    fail(fmt("tilt %.1f deg above max_tilt_deg %.1f", tilt_deg, b.max_tilt_deg));
  }
}

void Simulator::fail(const std::string& reason) {
  if (run_state_ == sim_status_t::STATE_RUNNING) {
    run_state_ = sim_status_t::STATE_FAILED;
    reason_ = reason;
    if (mode_ == CommandMode::kFailsafe) {
      reason_ += failsafe_cause_ == FailsafeCause::kTimeout ? " (failsafe after command timeout)"
                                                            : " (failsafe commanded)";
    }
    status_pending_ = true;
  }
  if (scenario_.bounds.stop_on_failure) done_ = true;
}

void Simulator::finish(const std::string& reason) {
  if (run_state_ == sim_status_t::STATE_RUNNING) {
    run_state_ = sim_status_t::STATE_FINISHED;
    reason_ = reason;
  }
  status_pending_ = true;
  done_ = true;
}

// ---------------------------------------------------------------- outputs

truth_t Simulator::truth() const {
  truth_t m;
  m.utime = phys_utime_;
  const VehicleState& s = state_;
  for (int i = 0; i < 3; ++i) {
    m.p_w[i] = s.p_w[i];
    m.v_w[i] = s.v_w[i];
    m.omega_b[i] = s.omega_b[i];
    m.landmark_p_w[i] = scenario_.landmark.p_w[i];
  }
  model::toWxyz(s.q_wb, m.q_wb);
  model::toWxyz(scenario_.landmark.q_wl.normalized(), m.landmark_q_wl);
  Vec3 p_wc;
  Quat q_wc;
  cameraPoseFromBody(s.p_w, s.q_wb, params_.camera_mount, &p_wc, &q_wc);
  const Vec3 p_c = q_wc.conjugate() * (scenario_.landmark.p_w - p_wc);
  model::toWxyz(model::bearingQuatFromVector(p_c), m.q_cl);
  // [p]_z; kept finite (clamped to ±1e6) when the landmark is at or behind the image plane.
  const double z = std::max(p_c.z(), 1e-6);
  m.s_true[0] = std::clamp(p_c.x() / z, -1e6, 1e6);
  m.s_true[1] = std::clamp(p_c.y() / z, -1e6, 1e6);
  m.d_true = p_c.norm();
  m.tag_in_view = renderer_->tagInView(p_wc, q_wc, scenario_.landmark.p_w, scenario_.landmark.q_wl,
                                       target_tag_size_m_);
  for (int i = 0; i < 4; ++i) m.motor_thrust_n[i] = s.thrust_n[i];
  return m;
}

sim_status_t Simulator::status() const {
  sim_status_t m;
  m.utime = phys_utime_;
  m.scenario = scenario_.name;
  m.state = run_state_;
  m.reason = reason_;
  m.progress = std::clamp(elapsedS() / scenario_.duration_s, 0.0, 1.0);
  m.commands_rejected = counters_.dropped();
  return m;
}

node_health_t Simulator::health() const {
  node_health_t h = transport::makeHealth(phys_utime_, "sim", counters_);
  h.failsafe_entries = failsafe_entries_;
  h.failsafe_exits = failsafe_exits_;
  h.failsafe_cause = node_health_t::FAILSAFE_NONE;
  if (failsafe_entries_ > 0) {
    h.failsafe_cause = failsafe_cause_ == FailsafeCause::kTimeout
                           ? std::int32_t{node_health_t::FAILSAFE_CONTROL_TIMEOUT}
                           : std::int32_t{node_health_t::FAILSAFE_COMMANDED};
  }
  return h;
}

template <class Msg>
void Simulator::enqueue(const std::string& channel, const Msg& msg, std::int64_t t,
                        double latency_s) {
  Pending p;
  p.channel = channel;
  const int n = msg.getEncodedSize();
  p.bytes.resize(static_cast<std::size_t>(n));
  msg.encode(p.bytes.data(), 0, n);
  pending_.emplace(t + std::llround(latency_s * 1e6), std::move(p));  // equal keys stay FIFO
}

void Simulator::sample(std::int64_t t) {
  const SensorParams& sp = params_.sensors;
  const double elapsed = elapsedS();
  const Faults& faults = scenario_.faults;
  const Eigen::Matrix3d R_bw = state_.q_wb.conjugate().toRotationMatrix();

  if (imu_s_.due(t)) {
    imu_s_.advance(start_utime_);
    Vec3 gyro = state_.omega_b;
    const Vec3 a_w = dyn_.acceleration(state_, motor_cmd_, scenario_.wind_w);
    Vec3 accel = R_bw * (a_w + Vec3(0.0, 0.0, params_.vehicle.gravity_mps2));
    imu_err_.apply(&gyro, &accel);  // biases evolve during dropouts too
    if (!faults.droppedOut("imu", elapsed)) {
      imu_t m;
      m.utime = t;
      for (int i = 0; i < 3; ++i) {
        m.gyro[i] = gyro[i];
        m.accel[i] = accel[i];
      }
      enqueue(transport::kImu, m, t, sp.imu_latency_s);
    }
  }
  if (vel_s_.due(t)) {
    vel_s_.advance(start_utime_);
    const double sigma = sp.noise_enabled ? sp.velocity_sigma_mps : 0.0;
    const Vec3 v_b = R_bw * state_.v_w + sigma * vel_rng_.normal3();
    if (!faults.droppedOut("velocity", elapsed)) {
      velocity_t m;
      m.utime = t;
      for (int i = 0; i < 3; ++i) m.v_body[i] = v_b[i];
      m.sigma = sp.velocity_sigma_mps;
      enqueue(transport::kVelocity, m, t, sp.velocity_latency_s);
    }
  }
  if (head_s_.due(t)) {
    head_s_.advance(start_utime_);
    const double sigma = sp.heading_sigma_deg * M_PI / 180.0;
    const double yaw = wrapPi(model::yawOf(state_.q_wb) + sp.heading_bias_deg * M_PI / 180.0 +
                              (sp.noise_enabled ? sigma : 0.0) * head_rng_.normal());
    if (!faults.droppedOut("heading", elapsed)) {
      heading_t m;
      m.utime = t;
      m.yaw = yaw;
      m.sigma = sigma;
      enqueue(transport::kHeading, m, t, sp.heading_latency_s);
    }
  }
  if (camera_enabled_ && cam_s_.due(t)) {
    cam_s_.advance(start_utime_);
    const std::int64_t seq = cam_seq_++;
    const double u = cam_rng_.uniform();          // drawn every frame: dropouts do not shift the
    const std::uint64_t noise = cam_rng_.bits();  // random sequence of later frames
    if (!faults.droppedOut("camera", elapsed) && !(u < faults.frame_drop_probability)) {
      RenderOptions o;
      o.noise_seed = noise;
      if (const Occlusion* occ = faults.occlusionAt(elapsed)) {
        o.draw_landmark = false;
        o.blank = occ->mode == "blank";
      }
      Vec3 p_wc;
      Quat q_wc;
      cameraPoseFromBody(state_.p_w, state_.q_wb, params_.camera_mount, &p_wc, &q_wc);
      image_t img;
      img.utime = t;
      img.seq = seq;
      renderer_->render(p_wc, q_wc, scene_, &img, o);
      enqueue(transport::kCamera, img, t, sp.camera_latency_s);
    }
  }
  if (truth_s_.due(t)) {
    truth_s_.advance(start_utime_);
    enqueue(kSimTruth, truth(), t, 0.0);
  }
  if (status_s_.due(t) || status_pending_) {
    if (status_s_.due(t)) status_s_.advance(start_utime_);
    status_pending_ = false;
    enqueue(transport::kSimStatus, status(), t, 0.0);
  }
  if (health_s_.due(t)) {
    health_s_.advance(start_utime_);
    enqueue(transport::kNodeHealth, health(), t, 0.0);
  }
}

void Simulator::deliverUpTo(std::int64_t t, transport::Publisher& out) {
  while (!pending_.empty() && pending_.begin()->first <= t) {
    const Pending& p = pending_.begin()->second;
    out.publishRaw(p.channel, p.bytes.data(), static_cast<int>(p.bytes.size()));
    pending_.erase(pending_.begin());
  }
}

void Simulator::advanceTo(std::int64_t t_utime, transport::Publisher& out) {
  if (t_utime <= now_utime_) return;
  while (!done_ && phys_utime_ + dt_us_ <= t_utime) {
    stepPhysics();
    sample(phys_utime_);
    deliverUpTo(phys_utime_, out);
  }
  now_utime_ = t_utime;
  deliverUpTo(t_utime, out);
}

}  // namespace pcvpc::sim
