#pragma once
/// @file
/// Scenarios (DESIGN §7, §10): the single description of a flight — initial state, landmark
/// pose, mission, duration, seed, failure bounds and fault injection. The sim flies the plant
/// side; the runners derive the controller's mission from the `mission:` section (positions
/// relative to the landmark) and the evaluation from the rest. The named scenarios are the files
/// of config/scenarios/ (`gate_reach_1` … `gate_reach_5`, `quarter_circle`,
/// `circle_fixed_heading`, …); every tool that takes a scenario takes a name or a path:
///
///   name: quarter_circle                  # default: the file name without .yaml
///   duration_s: 20                        # absent for a trajectory: 2.5 s + its duration + 2 s
///   seed: 1
///   initial: {p_w: [-2, 0, 3], v_w: [0, 0, 0], yaw_deg: 0}   # or q_wb: [w, x, y, z]
///   # initial: {at_path_start: true}     # at rest at the trajectory start, on its heading
///   landmark: {p_w: [6, 0, 3], q_wl: [0.5, -0.5, 0.5, -0.5]}
///   # or several landmarks (not with `landmark:`), each a frame L with an optional gate and its
///   # tags, see struct Landmark:
///   # landmarks:
///   #   - name: gate_a
///   #     p_w: [6, 0, 3]                 # L origin: the centre of the gate opening, in W [m]
///   #     q_wl: [0.5, -0.5, 0.5, -0.5]   # L -> W, as for `landmark:`
///   #     gate: {inner_m: 1.5, outer_m: 1.9}
///   #     tags: [{id: 1, size_m: 0.8, p_l: [0, -1.55, 0], q_lt: [1, 0, 0, 0]}]
///   wind_w: [0, 0, 0]
///   mission:                              # model/mission.hpp, relative to the landmark
///     # landmark_order: [gate_a, gate_b]  # with `landmarks:` only; default: the list's order
///     type: trajectory                    # gate_reach | trajectory | reference_image
///     trajectory: arc                     # arc | orbit (orbit_*) | waypoints (waypoints_l) | gates
///     arc: {centre_l: [0, 0], height_m: 0, radius_m: 8, phi_start_deg: 135, phi_end_deg: 225}
///     # orbit: orbit_radius_m: 6, orbit_height_m: 1.5, orbit_turns: 1, orbit_start_deg: 180,
///     #        orbit_direction: clockwise   (full circles about the landmark centre, facing it)
///     speed_mps: 8
///     passes: 3
///   bounds: {min_altitude_m: 0.3, max_distance_m: 40, max_tilt_deg: 80, stop_on_failure: true}
///   faults:
///     frame_drop_probability: 0.0                        # every frame of the run
///     frame_drops: [{t0_s: 5, t1_s: 7, probability: 0.2, seed: 1}]   # frames inside a window
///     occlusions: [{t0_s: 5, t1_s: 5.5, mode: tag}]      # mode: tag (landmark hidden) | blank
///     dropouts: [{stream: velocity, t0_s: 8, t1_s: 9}]   # imu | velocity | heading | camera
///   vehicle:                              # the vehicle, each key set once for every node that
///     camera_mount: {uptilt_deg: 20}      # reads it (vehicle_spec.hpp: camera mount or uptilt,
///     mass_kg: 1.5                        # camera intrinsics and lens, mass, thrust limits)
///   controller: {ocp: {q_p: 0.5}}         # per-node overrides: any key of that node's params
///   # estimator: {...}  perception: {...}  sim: {...}   (not a key the vehicle sets; no mission)
///
/// Times in faults are seconds since the scenario start (measurement time). A flight's params are
/// built-in defaults < the scenario's vehicle: and node sections < --config < command-line flags
/// (runner::stackFor, which every runner and tool calls).

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "pcvpc/model/mission.hpp"
#include "pcvpc/model/quaternion.hpp"
#include "pcvpc/model/trajectory.hpp"
#include "pcvpc/sim/vehicle_spec.hpp"

namespace pcvpc::params {
class ParamReader;
}

namespace pcvpc::sim {

using model::Quat;
using model::Vec2;
using model::Vec3;

/// Loaded by hand, not by a visit list: yaw_deg and q_wb are alternatives, and at_path_start
/// excludes both.
struct InitialState {
  Vec3 p_w{-2.0, 0.0, 3.0};      ///< [m]
  Vec3 v_w = Vec3::Zero();       ///< [m/s]
  Quat q_wb = Quat::Identity();  ///< attitude; YAML `yaw_deg` (level) or `q_wb` [w, x, y, z]
  Vec3 omega_b = Vec3::Zero();   ///< [rad/s]
  /// At rest at the start of the mission's trajectory, level, on its reference heading (the
  /// state above is then derived, see Scenario::deriveFromMission).
  bool at_path_start = false;
  void load(params::ParamReader& r);
};

struct LandmarkPose {
  Vec3 p_w{6.0, 0.0, 3.0};
  Quat q_wl{0.5, -0.5, 0.5, -0.5};

  template <class V>
  void visit(V& v) {
    v.field("p_w", p_w, -1e4, 1e4, "tag centre in W [m]");
    v.quaternion("q_wl", q_wl, "L -> W; default: upright, facing -x_W (renderer.hpp)");
  }
};

/// A square gate frame in the plane z_L = 0 of its landmark, centred on L's origin: four bars
/// between the opening (edge inner_m) and the outer edge (outer_m).
struct GateSpec {
  double inner_m = 0.0;  ///< edge of the square opening [m]
  double outer_m = 0.0;  ///< outer edge of the frame [m]
};

/// A tag of a landmark. T is the tag frame (origin at the tag centre, axes as L's in
/// renderer.hpp: x right and y down on the printed side, z into the tag).
struct TagSpec {
  int id = -1;                   ///< tag id in the family of render.tag_family [-]
  double size_m = 0.0;           ///< black-border edge (AprilTag's tagsize) [m]
  Vec3 p_l = Vec3::Zero();       ///< tag centre in L [m]
  Quat q_lt = Quat::Identity();  ///< T -> L; identity: in L's plane, facing -z_L like the gate
};

/// One landmark of a scenario's `landmarks:` list. Loaded by hand: `tags` is a sequence.
///   name  (required, unique), p_w [m] (L's origin in W, ±1e4), q_wl (L -> W, default upright
///   facing -x_W), gate {inner_m, outer_m} (optional; 0.01 ≤ inner_m < outer_m ≤ 100),
///   tags (1..64 entries, each {id (required, 0..1e6, unique in the scenario), size_m (required,
///   0.01..100), p_l (±100 m, default 0), q_lt (default identity)}),
///   bundle (default false; true needs ≥ 2 tags): perception measures the landmark as one from all
///   its tags (a tag bundle) and the landmark flown to is L itself, not its first tag.
struct Landmark {
  std::string name;
  Vec3 p_w{6.0, 0.0, 3.0};  ///< L's origin in W (the centre of a gate's opening) [m]
  Quat q_wl{0.5, -0.5, 0.5, -0.5};
  bool has_gate = false;
  GateSpec gate;
  std::vector<TagSpec> tags;
  bool bundle = false;
  void load(params::ParamReader& r);
  /// The pose of tags[i] in W: (p_w + q_wl p_l, q_wl ⊗ q_lt).
  LandmarkPose tagPose(std::size_t i) const;
  /// True for a landmark perception measures as one bundle of its tags (its frame L).
  bool isBundle() const { return bundle && tags.size() > 1; }
  /// The tags' ids, and their poses in L flat as p_l (x, y, z) then q_lt (w, x, y, z, unit) per
  /// tag: perception's bundle_ids and bundle_poses_l.
  std::vector<int> tagIds() const;
  std::vector<double> tagPosesL() const;
};

/// What the controller is asked to do (the runners configure the controller from it; the sim
/// uses it only to derive the start and the duration).
using Mission = model::MissionSpec;

struct FailureBounds {
  double min_altitude_m = 0.3;
  double max_distance_m = 40.0;
  double max_tilt_deg = 80.0;
  bool stop_on_failure = true;

  template <class V>
  void visit(V& v) {
    v.field("min_altitude_m", min_altitude_m, 0.0, 1000.0,
            "fail below this altitude, except in a failsafe's landing descent; 0 disables [m]");
    v.field("max_distance_m", max_distance_m, 0.1, 1e5,
            "fail farther than this from the landmark [m]");
    v.field("max_tilt_deg", max_tilt_deg, 1.0, 180.0, "fail when the thrust axis tilts more [deg]");
    v.flag("stop_on_failure", stop_on_failure,
           "false: keep simulating after a failure (the state stays failed)");
  }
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

/// Random frame drops inside a window: each CAMERA frame exposed in it is dropped with
/// `probability`. Whether a frame drops is a hash of (seed, exposure time), not a draw from the
/// sim's camera stream: the same window drops the same frames whatever else the run does, and
/// a window changes no other random number of the run.
struct FrameDrops : TimeWindow {
  double probability = 0.0;  ///< [0, 1]
  std::uint64_t seed = 1;    ///< which frames drop
  /// Whether the frame exposed at `t` [s since scenario start] drops.
  bool drops(double t) const;
};

/// Loaded by hand, not by a visit list: occlusions, dropouts and frame_drops are sequences of
/// windows.
struct Faults {
  double frame_drop_probability = 0.0;  ///< each CAMERA frame of the run drops with this chance
  std::vector<FrameDrops> frame_drops;  ///< more drops inside windows (on top of the global ones)
  std::vector<Occlusion> occlusions;
  std::vector<Dropout> dropouts;
  void load(params::ParamReader& r);
  /// No message of `stream` measured at `t` [s since scenario start]: inside a dropout of the
  /// stream, or, for "camera", a frame that a frame_drops window drops.
  bool droppedOut(const std::string& stream, double t) const;
  const Occlusion* occlusionAt(double t) const;
};

struct Scenario {
  std::string name = "default";
  double duration_s = 20.0;  ///< run length [s]
  /// True when `duration_s` was not given for a trajectory mission: it is then kArmingS + the
  /// trajectory's duration + kSettleS, re-derived when the mission changes.
  bool duration_from_mission = false;
  std::int64_t seed = 1;  ///< noise seed (every sensor stream derives its own)
  InitialState initial;
  /// The landmark the stack is flown towards, its origin at the target tag's centre: the
  /// `landmark:` section, or, with a `landmarks:` list, the pose in W of the first tag of the
  /// first landmark of `landmark_order` (the tag perception targets) — or, when that landmark
  /// is a bundle (`bundle: true`, measured as one by perception, runner::perceptionFor), its own
  /// frame L (p_w, q_wl). Trajectories, the truth's bearing and distance and the evaluation refer
  /// to it.
  LandmarkPose landmark;
  /// Several landmarks (the `landmarks:` section); empty for the single `landmark:` form, whose
  /// one tag (render.tag_id, render.tag_size_m) sits at L's origin inside the gate of
  /// render.gate_outer_m / gate_bar_m.
  std::vector<Landmark> landmarks;
  /// Names of `landmarks` in the order the mission visits them (`mission.landmark_order`;
  /// default: the list's order; a name may repeat). Empty for the single form.
  std::vector<std::string> landmark_order;
  Vec3 wind_w = Vec3::Zero();  ///< constant wind [m/s] (drag acts on the air-relative velocity)
  Mission mission;
  FailureBounds bounds;
  Faults faults;
  /// The vehicle flown (`vehicle:`): each key set once, on every node key it maps to.
  VehicleSpec vehicle;
  /// Per-node overrides: the `sim:`, `perception:`, `estimator:` and `controller:` sections as
  /// YAML text (a mapping; no entry when absent), loaded over the base params of that node by
  /// runner::stackFor. Loading checks that the sim's loads, that the controller's holds no
  /// `mission` (the mission is the `mission:` section) and that none sets a key the vehicle sets.
  std::map<std::string, std::string> node_params;
  /// The file the scenario was loaded from (what messages about it name); empty when built in code.
  std::string source;

  /// The node sections a scenario may carry, in the order runner::stackFor applies them.
  static const std::vector<std::string>& nodeSections();

  /// Time after a trajectory's end that a derived duration adds (the vehicle comes to rest) [s].
  static constexpr double kSettleS = 2.0;
  /// Time before the mission that a derived duration adds: the controller arms once the
  /// estimator has converged, 1.6–2.1 s after a start at rest (README "Reliability") [s].
  static constexpr double kArmingS = 2.5;

  void load(params::ParamReader& r);
  /// The landmark named `name`, nullptr when there is none.
  const Landmark* findLandmark(const std::string& name) const;
  /// Ids and sizes [m] of every tag of `landmarks`, the target tag first (empty for the single
  /// form: perception then uses its own accepted_ids and tag_size_m). Throws
  /// std::invalid_argument when landmark_order does not start with a landmark's name.
  std::vector<std::pair<int, double>> tagList() const;
  /// The mission's reference trajectory in the world frame (landmark at landmark.p_w), or nullptr
  /// when the mission is not a trajectory.
  std::unique_ptr<model::Trajectory> trajectory() const;
  /// Recomputes what follows from the mission: the target landmark (`landmark`, with a
  /// `landmarks:` list), the start (initial.at_path_start) and the run length
  /// (duration_from_mission). Loading calls it; call it after changing the mission or
  /// landmark_order.
  void deriveFromMission();
  /// trajectory: gates: the mission's course map (course_*) from `landmarks` in landmark_order,
  /// relative to the target tag, and its start from initial.p_w.
  void deriveCourse();
  /// This scenario with the trajectory flown at peak speed `speed_mps` and `passes` passes (the
  /// experiments' speed sweeps), start and duration re-derived. Throws std::invalid_argument for
  /// a mission that is not a trajectory or values outside the mission's ranges.
  Scenario atSpeed(double speed_mps, int passes) const;
};

/// The command line's overrides of a scenario, 0 keeping the scenario's own: peak speed and
/// passes (trajectory missions; start and duration re-derived) and the run length. Throws
/// params::ConfigError naming --speed / --passes for a mission that is not a trajectory.
Scenario withOverrides(const Scenario& scenario, double speed_mps, int passes, double duration_s);

/// The text of the scenario file of a flight as flown: the scenario file `source_path` with its
/// name, `mission:`, `vehicle:` and node sections replaced by `flown`'s (the command line's
/// overrides applied; a vehicle or section set in code included) and, when duration_s > 0, that
/// run length; `header` (comment lines) first. What pcvpc_mission_config --scenario-out writes for
/// the sim and the flight report. Throws params::ConfigError naming `written_name` when the text
/// does not load back to `flown` (name, duration, seed, initial state, landmark, mission, vehicle,
/// node sections).
std::string flownScenarioYaml(const std::string& source_path, const Scenario& flown,
                              double duration_s, const std::string& header,
                              const std::string& written_name);

/// The directory of the named scenarios: $PCVPC_SCENARIO_DIR, else the source tree's
/// config/scenarios.
std::string scenarioDirectory();

/// Names of the scenarios in scenarioDirectory() (file names without .yaml), sorted.
std::vector<std::string> scenarioNames();

/// The file of a scenario name (scenarioDirectory()/NAME.yaml), or `name_or_file` itself when it
/// is a path (contains '/' or ends in .yaml/.yml). Throws params::ConfigError for an unknown name.
std::string scenarioPath(const std::string& name_or_file);

/// A scenario name (a file of scenarioDirectory()) or a YAML file path (anything containing '/'
/// or ending in .yaml/.yml). Throws params::ConfigError for a bad file or an unknown name.
Scenario loadScenario(const std::string& name_or_file);

}  // namespace pcvpc::sim
