#pragma once
/// @file
/// The perception logic (no transport): one frame in, one detection out — AprilTag 3
/// detection, corner undistortion with the frame's own intrinsics, square-tag PnP, and the
/// bearing/distance feature of the paper §II-B. Inputs and outputs are the values of
/// perception_io.hpp; PerceptionNode converts them to and from CAMERA and TAG.

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pcvpc/perception/perception_io.hpp"
#include "pcvpc/perception/perception_params.hpp"
#include "pcvpc/perception/tag_pose.hpp"
#include "pcvpc/transport/input_counters.hpp"

struct apriltag_detector;
struct apriltag_family;
struct image_u8;

namespace pcvpc::perception {

/// Tag detection + PnP on single frames. Not thread-safe (one detector per instance).
class TagPerception {
 public:
  /// Creates the AprilTag family and detector; throws std::invalid_argument on a bad family or
  /// pose method (params loaded through PerceptionParams::load are already validated).
  explicit TagPerception(const PerceptionParams& params);
  ~TagPerception();  ///< frees the AprilTag detector and family
  TagPerception(const TagPerception&) = delete;
  TagPerception& operator=(const TagPerception&) = delete;

  /// Processes one frame. Always returns a detection: utime = frame.utime, image_seq = frame.seq,
  /// processed_utime as given [us]. When detected = false, `reason` says why,
  /// tag_id = -1 and the pose fields are zero / identity; the corners, centre, margin, hamming
  /// and reprojection error of the best rejected candidate are kept for diagnostics (zero when
  /// there was none). Invalid frames (format, size, truncation, intrinsics) are counted in
  /// counters().dropped_invalid and never touch the detector.
  ///
  /// The top-level fields are the target tag (params.targetId()); `tags` holds every accepted
  /// tag that passed the checks (the target included), ascending id, one per id (the best
  /// candidate that passes). Each tag's PnP uses its own size (params.tagSizeOf). A frame with
  /// accepted tags but no candidate of the target's id ends with kOtherTag; detector candidates
  /// whose id is not accepted are ignored and counted in wrongIdTags().
  ///
  /// When detected: p_c = PnP translation t [m]; distance = |t| [m]; bearing = t / |t|;
  /// q_cl = the minimal rotation taking e_z onto the bearing, built from θ(t/|t|, e_z) (paper
  /// §II-B, so that q_cl ⊙ e_z = bearing); q_ct = PnP rotation (tag frame, see tag_pose.hpp);
  /// corners_px and center_px in the distorted image, OpenCV pixel convention (AprilTag's
  /// +0.5 px offset removed).
  ///
  /// With a bundle (params.bundle_ids), any bundle tag plays the target's part in the reasons, and
  /// the top level is the landmark L from solveBundlePose over every measured bundle tag (weights
  /// by params.bundle_weighting); a tag whose corners the joint pose leaves more than
  /// max_reprojection_error_px off is dropped and the rest solved again. landmark_tags counts the
  /// tags used, flagged in_landmark in `tags`.
  TagDetection process(const ImageFrame& frame, std::int64_t processed_utime);

  /// received = valid frames processed; dropped_invalid = frames rejected by validation.
  const transport::InputCounters& counters() const { return counters_; }
  /// Detector candidates with an id not in accepted_ids, over all frames [-].
  std::int64_t wrongIdTags() const { return wrong_id_tags_; }
  /// How many frames ended with each reason (kNone = detected).
  const std::map<TagRejection, std::int64_t>& reasonCounts() const { return reason_counts_; }
  const PerceptionParams& params() const { return params_; }

  /// Validates a frame; returns kNone when usable, else why not.
  static TagRejection validateFrame(const ImageFrame& frame);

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

  /// Runs the detector on `im`; appends candidates with accepted ids, adds the others to
  /// `foreign`; returns all detections.
  int detect(const image_u8& im, std::vector<Candidate>* accepted, int* foreign);
  /// The frame undistorted to a pinhole camera with the same K (maps cached per intrinsics).
  const image_u8* rectified(const ImageFrame& frame, const model::PinholeCamera& camera);
  TagDetection finish(TagDetection det, TagRejection why);
  /// Bundle on: the joint PnP of the measured bundle tags in msg->tags into msg's top level,
  /// landmark_tags and the tags' in_landmark; kNone, or why the landmark is not measured.
  TagRejection measureLandmark(const model::PinholeCamera& camera, TagDetection* msg) const;

  PerceptionParams params_;
  PoseMethod pose_method_;
  apriltag_family* family_ = nullptr;
  apriltag_detector* detector_ = nullptr;
  void (*family_destroy_)(apriltag_family*) = nullptr;
  std::unique_ptr<RectifyCache> rectify_;
  transport::InputCounters counters_;
  std::map<TagRejection, std::int64_t> reason_counts_;
  std::int64_t wrong_id_tags_ = 0;
};

/// A detection with detected = false, every numeric field finite (zeros, identity quaternions)
/// and tag_id = -1.
TagDetection emptyDetection(std::int64_t utime, std::int64_t image_seq,
                            std::int64_t processed_utime, TagRejection why);

}  // namespace pcvpc::perception
