#pragma once
/// @file
/// The one place where perception's values (perception_io.hpp) meet the LCM messages: CAMERA
/// (image_t) in, TAG (tag_detection_t) out. PerceptionNode, the tests and the benchmark use
/// these; TagPerception never sees a message. Conversions copy field by field without
/// validation (TagPerception validates the frame), so message → value → message is exact.

#include <optional>
#include <string>

#include "pcvpc/image_t.hpp"
#include "pcvpc/perception/perception_io.hpp"
#include "pcvpc/tag_detection_t.hpp"

namespace pcvpc::perception {

/// The strings tag_detection_t.reason carries for each TagRejection (part of the TAG contract:
/// log tools and lcm-spy users read them).
namespace reason {
inline constexpr const char* kNoTag = "no_tag";
inline constexpr const char* kWrongId = "wrong_id";
inline constexpr const char* kOtherTag = "other_tag";
inline constexpr const char* kHamming = "hamming";
inline constexpr const char* kLowMargin = "low_margin";
inline constexpr const char* kPnpFailed = "pnp_failed";
inline constexpr const char* kReprojection = "reprojection";
inline constexpr const char* kBadFormat = "bad_format";
inline constexpr const char* kBadSize = "bad_size";
inline constexpr const char* kTruncated = "truncated";
inline constexpr const char* kBadIntrinsics = "bad_intrinsics";
inline constexpr const char* kOutOfOrder = "out_of_order";
inline constexpr const char* kUnknown = "unknown";
}  // namespace reason

/// "" for kNone, else the reason::* string.
std::string reasonString(TagRejection r);
/// The inverse of reasonString; kUnknown for a string it does not produce.
TagRejection rejectionOf(const std::string& reason);

/// A view of m's pixels (valid while m lives and is not modified), or nullopt when the message
/// contradicts itself (size field ≠ number of data bytes, which a decoded message never does).
/// A format other than "mono8" becomes PixelFormat::kUnsupported.
std::optional<ImageFrame> frameOf(const image_t& m);
/// A message owning a copy of the frame's pixels (format "mono8" for kMono8, "" otherwise).
image_t toMessage(const ImageFrame& f);

TagDetection fromMessage(const tag_detection_t& m);
tag_detection_t toMessage(const TagDetection& d);

}  // namespace pcvpc::perception
