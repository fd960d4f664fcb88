#pragma once
/// @file
/// Scenarios (DESIGN §7): initial state, landmark pose, mission (what the controller should do —
/// read by the runner, not by the simulator), duration, seed, failure bounds and fault injection.
/// Built-in named scenarios reproduce the paper's experiments; YAML files (config/scenarios/) give
/// the same fields:
///
///   name: gate_reach_3
///   duration_s: 20
///   seed: 3
///   initial: {p_w: [-2, 0, 3], v_w: [0, 0, 0], yaw_deg: 0}   # or q_wb: [w, x, y, z]
///   landmark: {p_w: [6, 0, 3], q_wl: [0.5, -0.5, 0.5, -0.5]}
///   wind_w: [0, 0, 0]
///   mission: {type: gate_reach, d_star_m: 2.0, s_star: [0, 0], speed_mps: 8, passes: 1}
///   bounds: {min_altitude_m: 0.3, max_distance_m: 40, max_tilt_deg: 80, stop_on_failure: true}
///   faults:
///     frame_drop_probability: 0.0
///     occlusions: [{t0_s: 5, t1_s: 5.5, mode: tag}]      # mode: tag (landmark hidden) | blank
///     dropouts: [{stream: velocity, t0_s: 8, t1_s: 9}]   # imu | velocity | heading | camera
///
/// Times in faults are seconds since the scenario start (measurement time).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pcvpc/model/quaternion.hpp"
#include "pcvpc/model/trajectory.hpp"

namespace pcvpc::params {
class ParamReader;
}

namespace pcvpc::sim {

using model::Quat;
using model::Vec2;
using model::Vec3;

struct InitialState {
  Vec3 p_w{-2.0, 0.0, 3.0};      ///< [m]
  Vec3 v_w = Vec3::Zero();       ///< [m/s]
  Quat q_wb = Quat::Identity();  ///< attitude; YAML `yaw_deg` (level) or `q_wb` [w, x, y, z]
  Vec3 omega_b = Vec3::Zero();   ///< [rad/s]
  void load(params::ParamReader& r);
};

struct LandmarkPose {
  Vec3 p_w{6.0, 0.0, 3.0};          ///< tag centre [m]
  Quat q_wl{0.5, -0.5, 0.5, -0.5};  ///< L -> W; default: upright, facing -x_W (renderer.hpp)
  void load(params::ParamReader& r);
};

/// What the controller is asked to do (the runner configures the controller from it).
struct Mission {
  std::string type = "gate_reach";  ///< hover | gate_reach | quarter_circle | circle_fixed_heading
  double d_star_m = 2.0;            ///< gate reaching: goal distance [m]
  Vec2 s_star = Vec2::Zero();       ///< gate reaching: goal image coordinates [-]
  double speed_mps = 8.0;           ///< trajectories: peak speed [m/s]
  int passes = 1;                   ///< trajectories: number of passes [-]
  void load(params::ParamReader& r);
  /// The reference trajectory for quarter_circle / circle_fixed_heading, else nullptr.
  std::unique_ptr<model::ArcTrajectory> trajectory() const;
};

struct FailureBounds {
  double min_altitude_m = 0.3;   ///< fail below this altitude; 0 disables [m]
  double max_distance_m = 40.0;  ///< fail farther than this from the landmark [m]
  double max_tilt_deg = 80.0;    ///< fail when the thrust axis tilts more [deg]
  bool stop_on_failure = true;   ///< false: keep simulating after a failure (state stays failed)
  void load(params::ParamReader& r);
};

struct TimeWindow {
  double t0_s = 0.0;  ///< start, since scenario start [s]
  double t1_s = 0.0;  ///< end (exclusive) [s]
  bool contains(double t) const { return t >= t0_s && t < t1_s; }
};

struct Occlusion : TimeWindow {
  std::string mode = "tag";  ///< tag: gate and tag not drawn; blank: black frame
};

struct Dropout : TimeWindow {
  std::string stream = "camera";  ///< imu | velocity | heading | camera: no messages in the window
};

struct Faults {
  double frame_drop_probability = 0.0;  ///< each CAMERA frame is dropped with this probability
  std::vector<Occlusion> occlusions;
  std::vector<Dropout> dropouts;
  void load(params::ParamReader& r);
  bool droppedOut(const std::string& stream, double t) const;
  const Occlusion* occlusionAt(double t) const;
};

struct Scenario {
  std::string name = "default";
  double duration_s = 20.0;  ///< run length [s]
  std::int64_t seed = 1;     ///< noise seed (every sensor stream derives its own)
  InitialState initial;
  LandmarkPose landmark;
  Vec3 wind_w = Vec3::Zero();  ///< constant wind [m/s] (drag acts on the air-relative velocity)
  Mission mission;
  FailureBounds bounds;
  Faults faults;

  void load(params::ParamReader& r);
};

/// Names of the built-in scenarios.
std::vector<std::string> builtinScenarioNames();

/// Built-in scenarios (DESIGN §7):
///  - gate_reach_1 … gate_reach_5: hovering at (-2, 6, 3), (-2, 3, 3), (-2, 0, 3), (-2, -3, 3),
///    (-2, -6, 3) with yaw -30°, -15°, 0°, 15°, 30°; goal s* = (0, 0), d* = 2 m; 20 s.
///  - quarter_circle: at rest at the start of model::quarterCircleSpec(speed, passes), facing the
///    arc centre; duration = trajectory duration + 2 s.
///  - circle_fixed_heading: at rest at the start of model::fixedHeadingCircleSpec(speed) (with
///    `passes` turns), heading 0; duration = trajectory duration + 2 s.
/// Landmark at (6, 0, 3) with the default q_wl; seed = 1. Throws std::invalid_argument for an
/// unknown name.
Scenario builtinScenario(const std::string& name, double speed_mps = 8.0, int passes = 1);

/// A built-in name, or a YAML file path (anything containing '/' or ending in .yaml/.yml).
/// Throws params::ConfigError for a bad file, std::invalid_argument for an unknown name.
Scenario loadScenario(const std::string& name_or_file, double speed_mps = 8.0, int passes = 1);

}  // namespace pcvpc::sim
