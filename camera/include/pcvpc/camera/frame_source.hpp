#pragma once
/// @file
/// Where frames come from, all through OpenCV: an image file or a folder of images (cv::imread),
/// a video file (cv::VideoCapture, FFMPEG backend), a V4L2 device `/dev/videoN` (V4L2 backend) or
/// a GStreamer pipeline `gst:<pipeline ending in appsink>` (GStreamer backend). Two
/// implementations behind one interface: image files, and everything cv::VideoCapture opens.
///
/// A source reads clocks only through the ReceiveClock it is given (the node's NodeClock and the
/// monotonic clock, both injectable), right after the driver hands a frame over and before it is
/// decoded, so that a frame's receive time does not include its decoding.

#include <opencv2/core.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>

namespace pcvpc::camera {

/// What the command line named.
enum class SourceKind {
  kImage,     ///< one image file
  kFolder,    ///< the images of a folder, in name order
  kVideo,     ///< a video file
  kDevice,    ///< a V4L2 device, /dev/videoN
  kPipeline,  ///< a GStreamer pipeline, gst:...
};
const char* kindName(SourceKind kind);
/// Files are played at a rate and stamped start + index / rate; the others are live.
inline bool isFileKind(SourceKind kind) {
  return kind == SourceKind::kImage || kind == SourceKind::kFolder || kind == SourceKind::kVideo;
}

/// Clocks a live source reads when a frame arrives. Both injectable for tests.
struct ReceiveClock {
  std::function<std::int64_t()> node_now;   ///< the node's NodeClock [us], message time base
  std::function<std::int64_t()> monotonic;  ///< CLOCK_MONOTONIC [us] (V4L2 buffer times' clock)
};

/// One frame as the source delivered it.
struct Frame {
  /// As decoded: 8-bit gray, BGR or BGRA. Its own pixels: no later read reuses them.
  cv::Mat image;
  std::string name;  ///< the image file it came from; the source's description otherwise
  std::int64_t receive_utime = 0;         ///< node clock when the driver handed it over [us]
  std::int64_t receive_monotonic_us = 0;  ///< CLOCK_MONOTONIC at the same instant [us]
  /// The driver's buffer time on CLOCK_MONOTONIC [us] (V4L2: the buffer's timestamp, which
  /// OpenCV's V4L2 backend reports as CAP_PROP_POS_MSEC); nullopt where the backend has none
  /// (files; GStreamer, whose POS_MSEC is the stream position).
  std::optional<std::int64_t> buffer_monotonic_us;
};

/// How to open a source.
struct SourceRequest {
  std::string spec;  ///< file, folder, /dev/videoN or gst:<pipeline>
  /// A V4L2 device is asked for this size and rate (the calibration's size, --rate); 0: the
  /// device's own. Files and pipelines ignore them (a pipeline sets its caps itself).
  int width_px = 0;
  int height_px = 0;
  double rate_hz = 0.0;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  /// Reads the next frame; false at the end of a file source, or when a live source delivers
  /// nothing (device gone, pipeline ended).
  virtual bool read(Frame* frame) = 0;
  /// Back to the first frame (--loop); false where the source cannot.
  virtual bool rewind() = 0;
  SourceKind kind() const { return kind_; }
  /// One line for messages: "folder /data/run1 (120 images)", "V4L2 device /dev/video0", ...
  const std::string& description() const { return description_; }
  /// A file source's own frame rate [Hz] (a video's FPS); 0 when it has none (images).
  virtual double nominalRateHz() const { return 0.0; }

 protected:
  FrameSource(SourceKind kind, std::string description)
      : kind_(kind), description_(std::move(description)) {}

 private:
  SourceKind kind_;
  std::string description_;
};

/// What `spec` names (by its form and, for paths, the file system), without opening it.
/// Throws params::ConfigError for a path that does not exist.
SourceKind classifySource(const std::string& spec);

/// Opens the source; throws params::ConfigError with the reason when it cannot (no such file,
/// not an image or video OpenCV decodes, a folder without images, a device or pipeline OpenCV
/// cannot open).
std::unique_ptr<FrameSource> openFrameSource(const SourceRequest& request,
                                             const ReceiveClock& clock);

}  // namespace pcvpc::camera
