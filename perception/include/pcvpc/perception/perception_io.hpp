#pragma once
/// @file
/// What goes into and comes out of the perception library, as plain values (no transport): a
/// camera frame as a non-owning view, and one tag detection. Only PerceptionNode
/// (perception_messages.hpp) converts them to and from CAMERA (image_t) and TAG
/// (tag_detection_t). Pixels: OpenCV convention, centre of pixel (0, 0) at (0, 0). Frames: C
/// camera (x right, y down, z optical axis), L landmark (= the tag frame, see tag_pose.hpp).

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "pcvpc/model/pcvpc_model.hpp"

namespace pcvpc::perception {

/// Pixel layouts; the detector runs on 8-bit grey only.
enum class PixelFormat {
  kMono8,        ///< one byte per pixel, row-major
  kUnsupported,  ///< anything else (answered with TagRejection::kBadFormat)
};

/// One camera frame: geometry, intrinsics and a view of pixels it does not own (they must
/// outlive the call it is passed to). Intrinsics NaN = unset (rejected as kBadIntrinsics).
struct ImageFrame {
  static constexpr double kUnset = std::numeric_limits<double>::quiet_NaN();

  std::int64_t utime = 0;  ///< exposure time [us]
  std::int64_t seq = 0;    ///< frame counter [-]
  int width_px = 0;
  int height_px = 0;
  int stride_bytes = 0;  ///< bytes per row, ≥ width_px for kMono8
  PixelFormat format = PixelFormat::kUnsupported;
  const std::uint8_t* data = nullptr;  ///< first byte of row 0
  std::size_t size_bytes = 0;          ///< bytes readable at data (= stride_bytes · height_px)
  double fx_px = kUnset;               ///< focal length x [px]
  double fy_px = kUnset;               ///< focal length y [px]
  double cx_px = kUnset;               ///< principal point x [px]
  double cy_px = kUnset;               ///< principal point y [px]
  /// Plumb-bob (k1, k2, p1, p2, k3) [-], OpenCV order (used when distortion_model is 0).
  std::array<double, 5> distortion{kUnset, kUnset, kUnset, kUnset, kUnset};
  /// The lens: image_t's distortion_model (0 plumb-bob, 1 rational polynomial, 2 equidistant;
  /// model::LensModel's values; another value is kBadIntrinsics) and, for models 1 and 2, the
  /// coefficients in OpenCV order (image_t's distortion_ext).
  int distortion_model = 0;
  std::array<double, 8> distortion_ext{0, 0, 0, 0, 0, 0, 0, 0};
};

/// The intrinsics and lens of a frame (its size, K, model and coefficients).
model::CameraIntrinsics intrinsicsOf(const ImageFrame& frame);

/// Why a frame gave no detection (kNone: detected).
enum class TagRejection {
  kNone,           ///< an accepted tag was found and its pose passed the checks
  kNoTag,          ///< no tag of the family in the frame
  kWrongId,        ///< only tags with ids not accepted
  kOtherTag,       ///< accepted tags in view, but not the target (PerceptionParams::target_id)
  kHamming,        ///< too many corrected bits
  kLowMargin,      ///< decision margin below the limit
  kPnpFailed,      ///< PnP failed / tag behind the camera / non-finite result
  kReprojection,   ///< pose reprojection error too big
  kBadFormat,      ///< format is not kMono8
  kBadSize,        ///< width/height/stride/size inconsistent
  kTruncated,      ///< fewer bytes than stride · height
  kBadIntrinsics,  ///< fx, fy ≤ 0 or a non-finite intrinsic / distortion coefficient
  kOutOfOrder,     ///< utime not after the previous frame's (decided by the node, not processed)
  kUnknown,        ///< a reason this library does not know (only from foreign messages)
};

/// One accepted tag of a frame: an id of PerceptionParams::accepted_ids whose decode and PnP pose
/// passed every check. Every numeric field is finite.
struct TagMeasurement {
  int tag_id = -1;  ///< AprilTag id
  /// Corners in the distorted image [px], AprilTag order.
  std::array<model::Vec2, 4> corners_px{model::Vec2::Zero(), model::Vec2::Zero(),
                                        model::Vec2::Zero(), model::Vec2::Zero()};
  model::Vec2 center_px = model::Vec2::Zero();   ///< image of the tag centre [px]
  model::Quat q_cl = model::Quat::Identity();    ///< bearing quaternion, q_cl ⊙ e_z = bearing_c
  model::Vec3 bearing_c = model::Vec3::UnitZ();  ///< unit vector camera → tag centre, in C [-]
  double distance_m = 0.0;                       ///< camera centre to tag centre [m]
  model::Vec3 p_lc_c = model::Vec3::Zero();      ///< tag centre in C from PnP [m]
  model::Quat q_ct = model::Quat::Identity();    ///< tag orientation in C from PnP
  double reprojection_error_px = 0.0;            ///< RMS over the four corners [px]
  double decision_margin = 0.0;                  ///< AprilTag decision margin [-]
  int hamming = 0;                               ///< corrected bits [-]
  bool in_landmark = false;  ///< in `tags`: its corners are in the bundle's joint PnP (top level)
};

/// One frame's result. The top-level fields are the current target tag
/// (PerceptionParams::target_id), the one the estimator fuses; `tags` lists every accepted tag of
/// the frame. Every numeric field is finite, also when not detected: the pose fields are
/// then zero / identity and the corners, centre, margin, hamming and reprojection error are those
/// of the best rejected candidate (zero when there was none) — diagnostics, not a measurement.
/// The measurement fields it inherits are the target's (tag_id −1 when not detected).
struct TagDetection : TagMeasurement {
  std::int64_t utime = 0;            ///< = the frame's utime [us]
  std::int64_t processed_utime = 0;  ///< when the result was ready [us]
  std::int64_t image_seq = 0;        ///< the frame's seq [-]
  bool detected = false;             ///< ⇔ reason == kNone once the frame is processed
  TagRejection reason = TagRejection::kNone;
  /// Landmark bundle (PerceptionParams::bundle_ids): how many tags the joint PnP of the top level
  /// used (they have in_landmark set in `tags`); 0 when the bundle is off or not detected. Then
  /// the inherited measurement fields are the landmark L (tag_detection_t.lcm): tag_id = the
  /// target's id, p_lc_c / bearing_c / distance_m / q_cl = L's origin, q_ct = L -> C.
  int landmark_tags = 0;
  /// Every accepted tag of the frame, the target included when detected, ascending tag_id (ids
  /// unique, at most kMaxTagsPerFrame).
  std::vector<TagMeasurement> tags;

  static constexpr std::size_t kMaxTagsPerFrame = 64;  ///< = transport::WireLimits
};

}  // namespace pcvpc::perception
