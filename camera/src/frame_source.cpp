#include "pcvpc/camera/frame_source.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <system_error>
#include <vector>

#include "pcvpc/params/params.hpp"

namespace pcvpc::camera {
namespace {

namespace fs = std::filesystem;
using params::ConfigError;

constexpr const char* kPipelinePrefix = "gst:";

// cv::imread flags for every image source: 8 bits per channel (16-bit files are scaled by OpenCV),
// gray kept gray, colour as BGR (an alpha channel dropped), so that the node's one conversion to
// mono8 is cv::cvtColor's.
constexpr int kImreadFlags = cv::IMREAD_ANYCOLOR;

bool readableImage(const fs::path& p) {
  try {
    return cv::haveImageReader(p.string());
  } catch (const cv::Exception&) {
    return false;
  }
}

/// An image file, or a folder's images in name order (byte order of the file names: zero-pad
/// numbered frames).
class ImageFilesSource : public FrameSource {
 public:
  ImageFilesSource(SourceKind kind, std::string description, std::vector<std::string> paths,
                   ReceiveClock clock)
      : FrameSource(kind, std::move(description)),
        paths_(std::move(paths)),
        clock_(std::move(clock)) {}

  bool read(Frame* frame) override {
    if (next_ >= paths_.size()) return false;
    const std::string& path = paths_[next_++];
    frame->receive_utime = clock_.node_now();
    frame->receive_monotonic_us = clock_.monotonic();
    frame->buffer_monotonic_us.reset();
    frame->name = path;
    frame->image = cv::imread(path, kImreadFlags);
    if (frame->image.empty()) throw ConfigError(path + ": cv::imread cannot decode this image");
    return true;
  }
  bool rewind() override {
    next_ = 0;
    return true;
  }

 private:
  std::vector<std::string> paths_;
  std::size_t next_ = 0;
  ReceiveClock clock_;
};

/// Whatever cv::VideoCapture opens: a video file (FFMPEG), a V4L2 device, a GStreamer pipeline.
class CaptureSource : public FrameSource {
 public:
  CaptureSource(SourceKind kind, std::string description, std::string target, int api,
                ReceiveClock clock)
      : FrameSource(kind, std::move(description)),
        target_(std::move(target)),
        api_(api),
        clock_(std::move(clock)) {}

  /// Opens the capture; false when OpenCV cannot.
  bool open(const SourceRequest& request) {
    try {
      if (!cap_.open(target_, api_)) return false;
    } catch (const cv::Exception&) {
      return false;
    }
    if (kind() == SourceKind::kDevice) {
      // Ask the device for the calibrated size and the rate; the first frame shows what it gave.
      if (request.width_px > 0) cap_.set(cv::CAP_PROP_FRAME_WIDTH, request.width_px);
      if (request.height_px > 0) cap_.set(cv::CAP_PROP_FRAME_HEIGHT, request.height_px);
      if (request.rate_hz > 0) cap_.set(cv::CAP_PROP_FPS, request.rate_hz);
    }
    v4l2_ = cap_.getBackendName() == "V4L2";
    return cap_.isOpened();
  }

  bool read(Frame* frame) override {
    if (!cap_.grab()) return false;
    frame->receive_utime = clock_.node_now();
    frame->receive_monotonic_us = clock_.monotonic();
    frame->buffer_monotonic_us.reset();
    frame->name = description();
    if (v4l2_) {
      // OpenCV's V4L2 backend reports the dequeued buffer's timestamp (CLOCK_MONOTONIC for
      // drivers that set V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) in ms; 0 before the first buffer.
      const double ms = cap_.get(cv::CAP_PROP_POS_MSEC);
      if (std::isfinite(ms) && ms > 0.0) frame->buffer_monotonic_us = std::llround(ms * 1000.0);
    }
    // A fresh Mat per frame: retrieve() would otherwise decode into the buffer of the Mat it is
    // given, which an earlier frame may still share.
    cv::Mat image;
    if (!cap_.retrieve(image) || image.empty()) return false;
    frame->image = image;
    return true;
  }

  bool rewind() override {
    if (kind() != SourceKind::kVideo) return false;
    cap_.release();
    return cap_.open(target_, api_) && cap_.isOpened();
  }

  double nominalRateHz() const override {
    if (kind() != SourceKind::kVideo) return 0.0;
    const double fps = cap_.get(cv::CAP_PROP_FPS);
    return std::isfinite(fps) && fps > 0.0 ? fps : 0.0;
  }

 private:
  std::string target_;
  int api_;
  ReceiveClock clock_;
  cv::VideoCapture cap_;
  bool v4l2_ = false;
};

std::vector<std::string> folderImages(const std::string& folder, std::size_t* skipped) {
  std::vector<std::string> paths;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(folder, ec)) {
    if (!e.is_regular_file(ec)) continue;
    if (readableImage(e.path())) {
      paths.push_back(e.path().string());
    } else {
      ++*skipped;
    }
  }
  if (ec) throw ConfigError(folder + ": cannot list the folder (" + ec.message() + ")");
  std::sort(paths.begin(), paths.end());
  return paths;
}

}  // namespace

const char* kindName(SourceKind kind) {
  switch (kind) {
    case SourceKind::kImage:
      return "image";
    case SourceKind::kFolder:
      return "folder";
    case SourceKind::kVideo:
      return "video";
    case SourceKind::kDevice:
      return "V4L2 device";
    case SourceKind::kPipeline:
      return "GStreamer pipeline";
  }
  return "?";
}

SourceKind classifySource(const std::string& spec) {
  if (spec.rfind(kPipelinePrefix, 0) == 0) return SourceKind::kPipeline;
  std::error_code ec;
  const fs::file_status st = fs::status(spec, ec);
  if (ec || !fs::exists(st)) {
    throw ConfigError(spec + ": no such file, folder or device" +
                      (spec.rfind("/dev/video", 0) == 0 ? " (is the camera connected?)" : ""));
  }
  if (fs::is_character_file(st)) return SourceKind::kDevice;
  if (fs::is_directory(st)) return SourceKind::kFolder;
  if (!fs::is_regular_file(st)) throw ConfigError(spec + ": not a file, folder or device");
  return readableImage(spec) ? SourceKind::kImage : SourceKind::kVideo;
}

std::unique_ptr<FrameSource> openFrameSource(const SourceRequest& request,
                                             const ReceiveClock& clock) {
  const std::string& spec = request.spec;
  const SourceKind kind = classifySource(spec);
  switch (kind) {
    case SourceKind::kImage:
      return std::make_unique<ImageFilesSource>(kind, "image " + spec,
                                                std::vector<std::string>{spec}, clock);
    case SourceKind::kFolder: {
      std::size_t skipped = 0;
      std::vector<std::string> paths = folderImages(spec, &skipped);
      if (paths.empty()) {
        throw ConfigError(spec + ": no image cv::imread can decode in this folder (" +
                          std::to_string(skipped) + " other files)");
      }
      const std::string description =
          "folder " + spec + " (" + std::to_string(paths.size()) + " images" +
          (skipped ? ", " + std::to_string(skipped) + " other files skipped" : "") + ")";
      return std::make_unique<ImageFilesSource>(kind, description, std::move(paths), clock);
    }
    case SourceKind::kVideo: {
      auto source =
          std::make_unique<CaptureSource>(kind, "video " + spec, spec, cv::CAP_FFMPEG, clock);
      if (!source->open(request)) {
        throw ConfigError(spec +
                          ": neither an image cv::imread decodes nor a video OpenCV's "
                          "FFMPEG backend opens");
      }
      return source;
    }
    case SourceKind::kDevice: {
      auto source =
          std::make_unique<CaptureSource>(kind, "V4L2 device " + spec, spec, cv::CAP_V4L2, clock);
      if (!source->open(request)) {
        throw ConfigError(spec +
                          ": OpenCV's V4L2 backend cannot open this device (not a "
                          "capture device, in use, or no permission)");
      }
      return source;
    }
    case SourceKind::kPipeline: {
      const std::string pipeline = spec.substr(std::char_traits<char>::length(kPipelinePrefix));
      auto source = std::make_unique<CaptureSource>(kind, "GStreamer pipeline '" + pipeline + "'",
                                                    pipeline, cv::CAP_GSTREAMER, clock);
      if (pipeline.empty() || !source->open(request)) {
        throw ConfigError(spec +
                          ": OpenCV's GStreamer backend cannot start this pipeline (it "
                          "must end in appsink; gst-launch-1.0 shows why a pipeline "
                          "fails)");
      }
      return source;
    }
  }
  throw ConfigError(spec + ": unknown source");
}

}  // namespace pcvpc::camera
