#pragma once
/// @file
/// The perception logic (no transport): one CAMERA frame in, one TAG result out — AprilTag 3
/// detection, corner undistortion with the frame's own intrinsics, square-tag PnP, and the
/// bearing/distance feature of the paper §II-B.

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pcvpc/image_t.hpp"
#include "pcvpc/perception/perception_params.hpp"
#include "pcvpc/perception/tag_pose.hpp"
#include "pcvpc/tag_detection_t.hpp"
#include "pcvpc/transport/hygiene.hpp"

struct apriltag_detector;
struct apriltag_family;
struct image_u8;

namespace pcvpc::perception {

/// Reasons published in tag_detection_t.reason when detected = false.
namespace reason {
inline constexpr const char* kNoTag = "no_tag";          ///< no tag of the family in the frame
inline constexpr const char* kWrongId = "wrong_id";      ///< only tags with ids not accepted
inline constexpr const char* kHamming = "hamming";       ///< too many corrected bits
inline constexpr const char* kLowMargin = "low_margin";  ///< decision margin below the limit
inline constexpr const char* kPnpFailed = "pnp_failed";  ///< PnP failed / tag behind the camera
inline constexpr const char* kReprojection = "reprojection";  ///< pose reprojection error too big
inline constexpr const char* kBadFormat = "bad_format";       ///< format is not "mono8"
inline constexpr const char* kBadSize = "bad_size";     ///< width/height/stride/size inconsistent
inline constexpr const char* kTruncated = "truncated";  ///< fewer bytes than stride * height
inline constexpr const char* kBadIntrinsics = "bad_intrinsics";  ///< fx, fy ≤ 0 or non-finite
inline constexpr const char* kOutOfOrder = "out_of_order";  ///< utime not after the previous frame
}  // namespace reason

/// Tag detection + PnP on single frames. Not thread-safe (one detector per instance).
class TagPerception {
 public:
  /// Creates the AprilTag family and detector; throws std::invalid_argument on a bad family or
  /// pose method (params loaded through PerceptionParams::load are already validated).
  explicit TagPerception(const PerceptionParams& params);
  ~TagPerception();  ///< frees the AprilTag detector and family
  TagPerception(const TagPerception&) = delete;
  TagPerception& operator=(const TagPerception&) = delete;

  /// Processes one frame. Always returns a message: utime = frame.utime, image_seq = frame.seq,
  /// processed_utime as given [us]. When detected = false, `reason` says why (reason::*),
  /// tag_id = -1 and the pose fields are zero / identity; the corners, centre, margin, hamming
  /// and reprojection error of the best rejected candidate are kept for diagnostics (zero when
  /// there was none). Invalid frames (format, size, truncation, intrinsics) are counted in
  /// counters().dropped_invalid and never touch the detector.
  ///
  /// When detected: p_c = PnP translation t [m]; distance = |t| [m]; bearing = t / |t|;
  /// q_cl = the minimal rotation taking e_z onto the bearing, built from θ(t/|t|, e_z) (paper
  /// §II-B, so that q_cl ⊙ e_z = bearing); q_ct = PnP rotation (tag frame, see tag_pose.hpp);
  /// corners_px and center_px in the distorted image, OpenCV pixel convention (AprilTag's
  /// +0.5 px offset removed).
  tag_detection_t process(const image_t& frame, std::int64_t processed_utime);

  /// received = valid frames processed; dropped_invalid = frames rejected by validation.
  const transport::InputCounters& counters() const { return counters_; }
  /// How many frames ended with each reason ("" = detected).
  const std::map<std::string, std::int64_t>& reasonCounts() const { return reason_counts_; }
  const PerceptionParams& params() const { return params_; }

  /// Validates a frame; returns "" when usable, else a reason::* string.
  static std::string validateFrame(const image_t& frame);

 private:
  /// Detector output for one tag with an accepted id, corners in this project's pixel convention.
  struct Candidate {
    int id = -1;
    int hamming = 0;
    double margin = 0.0;
    std::array<model::Vec2, 4> corners;
    model::Vec2 center{0, 0};
  };
  struct RectifyCache;

  /// Runs the detector on `im`; appends candidates with accepted ids; returns all detections.
  int detect(const image_u8& im, std::vector<Candidate>* accepted);
  /// The frame undistorted to a pinhole camera with the same K (maps cached per intrinsics).
  const image_u8* rectified(const image_t& frame, const model::PinholeCamera& camera);
  tag_detection_t finish(tag_detection_t msg, const char* why);

  PerceptionParams params_;
  PoseMethod pose_method_;
  apriltag_family* family_ = nullptr;
  apriltag_detector* detector_ = nullptr;
  void (*family_destroy_)(apriltag_family*) = nullptr;
  std::unique_ptr<RectifyCache> rectify_;
  transport::InputCounters counters_;
  std::map<std::string, std::int64_t> reason_counts_;
};

/// A tag_detection_t with detected = false, every numeric field finite (zeros, identity
/// quaternions) and tag_id = -1.
tag_detection_t emptyDetection(std::int64_t utime, std::int64_t image_seq,
                               std::int64_t processed_utime, const std::string& why);

}  // namespace pcvpc::perception
