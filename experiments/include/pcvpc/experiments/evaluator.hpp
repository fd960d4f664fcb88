#pragma once
/// @file
/// Flight evaluation from the message stream (DESIGN §7 success criteria). Used identically by the
/// lockstep runner (fed live) and by `./pcvpc fly` (fed from the flight log afterwards). It reads
/// SIM_TRUTH: evaluation is allowed to, the flight nodes are not.

#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pcvpc/controller/controller_params.hpp"
#include "pcvpc/model/camera.hpp"
#include "pcvpc/model/trajectory.hpp"
#include "pcvpc/sim/scenario.hpp"

namespace pcvpc::experiments {

/// Where the image ends and where the controller's FOV constraint lies, in normalised image
/// coordinates s = (x/z, y/z) of the real camera.
struct ImageBounds {
  model::Vec2 edge_min, edge_max;  ///< outer pixel borders [-]
  model::Vec2 fov_min, fov_max;    ///< OcpParams s_min, s_max [-]

  /// Edges from the intrinsics (pixel centres at 0 … width−1, borders half a pixel beyond;
  /// distortion ignored), FOV bounds from the OCP.
  static ImageBounds of(const model::CameraIntrinsics& camera, const controller::OcpParams& ocp);
  /// Distance of s to the nearest image edge (negative outside) [-].
  double marginToEdge(double s_x, double s_y) const;
  /// How far s lies beyond the FOV constraint [fov_min, fov_max] (0 inside) [-].
  double beyondFov(double s_x, double s_y) const;
};

struct EvaluationSpec {
  enum class Kind { kGateReach, kTrajectory };
  Kind kind = Kind::kGateReach;
  std::string scenario;  ///< name, for reports
  // Gate reaching.
  model::Vec3 goal_p_w{3.9, 0.0, 2.95};  ///< body position where s* = 0, d = d* [m]
  double converge_pos_m = 0.3;           ///< [m]
  double converge_vel_mps = 0.3;         ///< [m/s]
  double converge_time_limit_s = 15.0;   ///< [s] since the start
  bool require_every_frame = true;       ///< tag detected in every camera frame
  // Trajectory tracking.
  std::shared_ptr<const model::Trajectory> trajectory;  ///< reference in W (mission clock)
  double max_tracking_error_m = 1.5;                    ///< [m]
  double max_tag_lost_s = 0.2;                          ///< longest stretch without a detection [s]
  // Both.
  double min_altitude_m = 0.3;  ///< [m]
  /// Windows in which the rules above do not apply, in the evaluator's time (TrackPoint::t_s:
  /// since the first SIM_TRUTH sample). A fault campaign excuses [fault start, fault end +
  /// recovery]: inside, the tag may be lost or leave the image, the vehicle may leave the track or
  /// descend, the controller may be in failsafe, and a gate reach's convergence neither starts
  /// nor breaks. A tag loss is judged by its part outside the windows. A failure the sim reports
  /// (crash, flip, distance) counts wherever it happens.
  std::vector<sim::TimeWindow> excused;
  bool isExcused(double t_s) const;
  /// Image edges for the FOV margin, and the FOV constraint (plots); the default camera and OCP
  /// unless the runner sets the flown ones.
  ImageBounds image = ImageBounds::of(model::CameraIntrinsics(), controller::OcpParams());
};

/// One SIM_TRUTH sample with what the evaluator derived for it.
struct TrackPoint {
  double t_s;  ///< since the first truth sample [s]
  model::Vec3 p_w, v_w;
  model::Quat q_wb;
  double yaw_rad;
  double s_x, s_y, d;  ///< true image coordinates and distance
  bool in_view;
  bool has_ref;
  model::Vec3 p_ref_w;      ///< reference position (trajectory runs) [m]
  double tracking_error_m;  ///< |p - p_ref| (NaN before the mission clock starts)
  double mission_time_s;    ///< NaN before the mission clock starts
};

struct FlightSummary {
  std::string scenario;
  bool success = false;
  std::string reason;  ///< why it failed ("" on success)
  double duration_s = 0;
  double time_to_converge_s = -1;  ///< gate reaching, -1 if never
  double average_speed_mps = 0;    ///< gate reaching: path length / time to converge
  double final_position_error_m = 0;
  double tracking_rmse_m = 0, tracking_max_m = 0;
  double max_altitude_change_m = 0;
  double min_plan_fov_margin = 0;  ///< min over MPC_PLAN.min_image_margin [-]
  double min_true_fov_margin = 0;  ///< min over truth of the distance of s to the image edge [-]
  /// max over truth of how far the true feature s went beyond the controller's FOV constraint
  /// (ImageBounds::beyondFov; the plan keeps the predicted feature inside) [-]
  double max_true_fov_violation = 0;
  double tag_lost_total_s = 0, tag_lost_longest_s = 0;
  double judged_tag_lost_longest_s = 0;  ///< longest loss outside EvaluationSpec::excused [s]
  int frames = 0, detections = 0;
  double solve_p50_ms = 0, solve_p99_ms = 0, solve_max_ms = 0;
  int solver_failures = 0;
  int failsafe_commands = 0;  ///< CONTROL in MODE_FAILSAFE or MODE_VELOCITY_HOLD after arming
  double max_tilt_deg = 0;  ///< largest tilt of the thrust axis over the truth track [deg]
  double mean_abs_s = 0;    ///< mean |s_c| of the true feature [-]
  std::string sim_state;    ///< last SIM_STATUS state ("finished"/"failed"/"running")
  std::string sim_reason;
  std::string toJson() const;
};

/// A row of trials tallied: its successes and the true feature's largest excess over the FOV bound
/// (FlightSummary::max_true_fov_violation), over all trials and over the successful ones.
struct RowTally {
  int successes = 0;
  double max_true_fov_violation = 0;
  double max_true_fov_violation_successful = 0;

  void add(const FlightSummary& s) {
    successes += s.success;
    max_true_fov_violation = std::max(max_true_fov_violation, s.max_true_fov_violation);
    if (s.success) {
      max_true_fov_violation_successful =
          std::max(max_true_fov_violation_successful, s.max_true_fov_violation);
    }
  }
};

class FlightEvaluator;
/// The largest true tilt (thrust axis from vertical) over the track points at or after `from_s`
/// (the track's time, since the first truth sample) [deg]; 0 when there are none.
double maxTiltFromDeg(const FlightEvaluator& e, double from_s);

class FlightEvaluator {
 public:
  explicit FlightEvaluator(const EvaluationSpec& spec);
  /// Feeds one message (any channel; unknown channels are ignored) received at `utime` [us] (the
  /// log event's or the lockstep runner's time): a message whose own utime is more than 1 s from
  /// it is dropped like any malformed one.
  void observe(const std::string& channel, std::int64_t utime, const void* data, int size);
  FlightSummary summary() const;
  const EvaluationSpec& spec() const { return spec_; }
  const std::vector<TrackPoint>& track() const { return track_; }
  /// Detections: (t_s, s_x, s_y, distance) in the real camera, for image-space plots.
  struct FeaturePoint {
    double t_s, s_x, s_y, d;
  };
  const std::vector<FeaturePoint>& features() const { return features_; }
  /// Per detected TAG frame: the tags of a landmark bundle in its joint PnP (tag_detection_t
  /// landmark_tags, 0 for a single-tag landmark) and which (bit tag_id mod 64 of the entries of
  /// tags[] flagged in_landmark). Not kept in trial records.
  struct TagUsePoint {
    double t_s = 0.0;
    int landmark_tags = 0;
    std::uint64_t mask = 0;
  };
  const std::vector<TagUsePoint>& tagUse() const { return tag_use_; }
  /// A finished flight read back from a trial record (a campaign shard): the spec it was judged
  /// by, its track and its detections. Only the track, the detections and the spec are restored;
  /// the flight's FlightSummary is the one the record keeps, not summary() of this object.
  static std::shared_ptr<FlightEvaluator> restored(const EvaluationSpec& spec,
                                                   std::vector<TrackPoint> track,
                                                   std::vector<FeaturePoint> features);

 private:
  EvaluationSpec spec_;
  std::vector<TrackPoint> track_;
  std::vector<FeaturePoint> features_;
  std::vector<TagUsePoint> tag_use_;
  std::vector<double> solve_ms_;
  std::int64_t t0_ = -1;
  // Mission clock, from REFERENCE.
  bool have_ref_ = false;
  std::int64_t ref_utime_ = 0;
  double ref_mission_s_ = 0;
  /// Seconds since the first truth sample of a message time (0 before it).
  double sinceStart(std::int64_t utime) const;
  // Tag loss bookkeeping over TAG messages (one per frame).
  std::int64_t last_detect_utime_ = -1;
  /// Ended lost stretches: first missed frame to the next detection [s, evaluator time].
  std::vector<std::pair<double, double>> lost_stretches_;
  std::int64_t last_frame_utime_ = -1;
  std::int64_t lost_start_utime_ = -1;
  int frames_ = 0, detections_ = 0;
  int judged_missed_frames_ = 0;  ///< frames without a detection outside the excused windows
  double min_plan_margin_ = 1e9;
  int solver_failures_ = 0, failsafe_ = 0;
  int judged_failsafe_ = 0;  ///< failsafe commands outside the excused windows
  std::string sim_state_ = "running", sim_reason_;
};

}  // namespace pcvpc::experiments
