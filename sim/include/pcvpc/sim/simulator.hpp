#pragma once
/// @file
/// The steppable simulator (no LCM inside): plant + rate loop + command handling + sensors +
/// camera. Deterministic for a scenario seed. Used by the real-time node (sim_main.cpp) and the
/// lockstep runner.
///
/// Time: physics advances on a fixed grid of 1e6 / physics_hz µs from `start_utime` (RK4 + rate
/// loop each step). Every measurement is taken at a grid time: IMU/VELOCITY/HEADING/SIM_TRUTH/
/// SIM_STATUS/NODE_HEALTH periods are multiples of the default 1 ms grid; CAMERA frames (30 Hz) are
/// exposed at the first grid time at or after start + round(k · 1e6 / camera_hz), so their utime
/// (= exposure time) has ±0.5 ms jitter around the nominal 33.33 ms period. A message's delivery
/// time is its measurement time + the stream's latency; advanceTo() publishes in delivery order
/// (ties: measurement order).
///
/// Commands (CONTROL): the last valid command is held (zero-order hold) from the time it is
/// received. Rejected and counted in sim_status_t.commands_rejected: undecodable, non-finite,
/// unknown mode, a utime not after the previous command's, or — for MODE_MPC and
/// MODE_PLAN_HOLD, the modes whose thrust and rates are followed — thrust outside
/// [thrust_min_mps2, thrust_max_mps2] or |ω_i| > rate_max_rad_s.
///
/// The autopilot owns the last resort (DESIGN §10): it flies its own hover and failsafe laws on
/// its own attitude estimate (here the true state; it stands for the flight controller's
/// estimator), never the commanded thrust and rates of these modes:
/// - Hover hold (kHoverHold): before the first command (the vehicle starts hovering: level,
///   thrust for zero vertical speed, motors at hover thrust) and on MODE_IDLE: level, zero
///   vertical speed, indefinitely.
/// - Failsafe (kFailsafe): entered on a CONTROL with MODE_FAILSAFE (the controller has decided it
///   cannot fly: stale estimate, solver failures, …) and when no valid command has arrived for
///   more than timeout_s (0.2 s) after one did. Both run the same law: level, hold zero vertical
///   speed for failsafe_hover_s, then descend at failsafe_descent_mps and land (level, at that
///   speed). Further MODE_FAILSAFE commands keep the link alive and the running failsafe's timer.
/// A valid MODE_MPC / MODE_PLAN_HOLD command leaves either for command following (a MODE_IDLE one
/// for hover hold). Failsafe entries and exits and the cause of the last one (timeout or
/// commanded) are counted in NODE_HEALTH.
///
/// End of run: finished when the duration elapses; failed (reason in SIM_STATUS) on: altitude below
/// bounds.min_altitude_m, distance to the landmark above bounds.max_distance_m, tilt above
/// bounds.max_tilt_deg, a hard ground impact, or a non-finite state. With stop_on_failure the
/// simulation stops at the failure; done() becomes true and a final SIM_STATUS is published.

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pcvpc/control_cmd_t.hpp"
#include "pcvpc/node_health_t.hpp"
#include "pcvpc/sim/quadrotor.hpp"
#include "pcvpc/sim/renderer.hpp"
#include "pcvpc/sim/scenario.hpp"
#include "pcvpc/sim/sensors.hpp"
#include "pcvpc/sim/sim_params.hpp"
#include "pcvpc/sim_status_t.hpp"
#include "pcvpc/transport/hygiene.hpp"
#include "pcvpc/transport/publisher.hpp"
#include "pcvpc/truth_t.hpp"

namespace pcvpc::sim {

/// The scene of a scenario: the single landmark's object (renderer.landmarkObject at
/// scenario.landmark), or, for a `landmarks:` list, per landmark its gate (when it has one) and
/// one object per tag at its pose in W. Throws std::invalid_argument for a tag id outside the
/// renderer's family.
std::vector<SceneObject> sceneObjects(const Scenario& scenario, SceneRenderer& renderer);

class Simulator {
 public:
  /// Which source drives the rate-loop setpoint.
  enum class CommandMode {
    kHoverHold,  ///< no command yet (or MODE_IDLE): hover in place
    kCommand,    ///< following the held CONTROL command
    kFailsafe,   ///< MODE_FAILSAFE or command timeout: level, hover, then descend and land
  };
  /// Why the failsafe runs.
  enum class FailsafeCause {
    kTimeout,    ///< no valid CONTROL for longer than command.timeout_s
    kCommanded,  ///< a CONTROL with MODE_FAILSAFE
  };
  /// The last ground contact from the air (true state).
  struct Touchdown {
    std::int64_t utime = 0;  ///< physics time of the contact [us]
    double speed_mps = 0.0;  ///< downward speed at contact [m/s]
    double tilt_deg = 0.0;   ///< tilt of the thrust axis at contact [deg]
    bool crash = false;      ///< faster or more tilted than the vehicle's touchdown limits
  };

  /// Builds the plant at the scenario's initial state (motors at hover thrust) at `start_utime`
  /// [µs]. Throws std::invalid_argument for inconsistent params (e.g. an unknown tag id).
  Simulator(const SimParams& params, const Scenario& scenario, std::int64_t start_utime);
  ~Simulator();
  Simulator(Simulator&&) noexcept;
  Simulator& operator=(Simulator&&) noexcept;

  /// Advances simulated time to t_utime [µs], publishing (through `out`, encoded, in delivery
  /// order) every message whose delivery time (measurement time + latency) falls in
  /// (previous now, t_utime]. Times before the current time are ignored.
  void advanceTo(std::int64_t t_utime, transport::Publisher& out);

  /// Applies a CONTROL payload received at now_utime (decodes + validates; false if rejected).
  bool receiveControl(const void* data, int size, std::int64_t now_utime);
  /// Applies a decoded command received at now_utime (validates; false if rejected).
  bool applyControl(const control_cmd_t& cmd, std::int64_t now_utime);

  /// Last time advanced to [µs] (the physics state is at the last grid time <= this).
  std::int64_t nowUtime() const { return now_utime_; }
  /// Truth at the current physics time.
  truth_t truth() const;
  sim_status_t status() const;
  /// NODE_HEALTH of the CONTROL input (also published at 1 Hz by advanceTo).
  node_health_t health() const;
  /// Finished or failed (and stopped).
  bool done() const { return done_; }
  /// Rendering off for fast physics-only runs (no CAMERA messages; truth still has tag_in_view).
  void setCameraEnabled(bool on) { camera_enabled_ = on; }

  // --- introspection (tests, runner) ---
  const VehicleState& state() const { return state_; }
  CommandMode commandMode() const { return mode_; }
  /// The running (or last) failsafe's cause; meaningful once failsafeEntries() > 0.
  FailsafeCause failsafeCause() const { return failsafe_cause_; }
  std::int64_t failsafeEntries() const { return failsafe_entries_; }
  std::int64_t failsafeExits() const { return failsafe_exits_; }
  /// The last touchdown (nullopt while the vehicle has not come down from the air).
  const std::optional<Touchdown>& lastTouchdown() const { return touchdown_; }
  const transport::InputCounters& counters() const { return counters_; }
  std::int64_t physicsUtime() const { return phys_utime_; }
  const Scenario& scenario() const { return scenario_; }
  const SimParams& params() const { return params_; }
  const QuadrotorDynamics& dynamics() const { return dyn_; }
  SceneRenderer& renderer() { return *renderer_; }
  /// What the camera renders: sceneObjects(scenario(), renderer()).
  const std::vector<SceneObject>& scene() const { return scene_; }
  /// Seconds since the scenario start of the physics state.
  double elapsedS() const { return static_cast<double>(phys_utime_ - start_utime_) / 1e6; }

 private:
  struct Pending {
    std::string channel;
    std::vector<std::uint8_t> bytes;
  };
  /// A periodic stream: k-th sample nominally at start + round(k · 1e6 / rate).
  struct Schedule {
    double rate_hz = 1.0;
    std::int64_t k = 1;
    std::int64_t next = 0;  // nominal time of sample k
    void init(std::int64_t start, double rate);
    bool due(std::int64_t t) const { return t >= next; }
    void advance(std::int64_t start);
  };

  void stepPhysics();
  void setpoint(Vec3* omega_sp, double* c) const;
  void hoverSetpoint(double vz_sp, Vec3* omega_sp, double* c) const;
  void enterFailsafe(FailsafeCause cause, std::int64_t utime);
  void checkBounds();
  void fail(const std::string& reason);
  void finish(const std::string& reason);
  void sample(std::int64_t t);
  template <class Msg>
  void enqueue(const std::string& channel, const Msg& msg, std::int64_t measurement_utime,
               double latency_s);
  void deliverUpTo(std::int64_t t, transport::Publisher& out);

  SimParams params_;
  Scenario scenario_;
  QuadrotorDynamics dyn_;
  RateController rate_;
  std::unique_ptr<SceneRenderer> renderer_;
  std::vector<SceneObject> scene_;
  double target_tag_size_m_ = 0.0;  // edge of the tag at scenario_.landmark [m]
  VehicleState state_;
  Vec4 motor_cmd_ = Vec4::Zero();

  std::int64_t start_utime_, phys_utime_, now_utime_, dt_us_;
  double dt_s_;

  // Commands.
  CommandMode mode_ = CommandMode::kHoverHold;
  bool have_command_ = false;
  double cmd_thrust_ = 0.0;
  Vec3 cmd_omega_ = Vec3::Zero();
  std::int64_t last_rx_utime_ = 0;   // receive time of the last valid command
  std::int64_t failsafe_start_ = 0;  // when the running failsafe began [us]
  FailsafeCause failsafe_cause_ = FailsafeCause::kTimeout;
  std::int64_t failsafe_entries_ = 0;
  std::int64_t failsafe_exits_ = 0;
  std::optional<Touchdown> touchdown_;
  transport::InputCounters counters_;
  transport::MonotonicGate cmd_gate_;

  // Run state.
  std::int8_t run_state_;
  std::string reason_;
  bool done_ = false;
  bool status_pending_ = false;  // publish a SIM_STATUS at the next delivery (state change)
  bool camera_enabled_ = true;

  // Sensors.
  ImuErrorModel imu_err_;
  GaussianRng vel_rng_, head_rng_, cam_rng_;
  Schedule imu_s_, vel_s_, head_s_, cam_s_, truth_s_, status_s_, health_s_;
  std::int64_t cam_seq_ = 0;

  std::multimap<std::int64_t, Pending> pending_;  // delivery time -> message (FIFO for ties)
};

}  // namespace pcvpc::sim
