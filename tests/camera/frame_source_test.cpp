// Frame sources and stamps: a folder plays in name order and skips what is not an image, a
// video file and a GStreamer pipeline deliver the frames written (in order, compared pixel by
// pixel with the source), sources that cannot be opened are errors with the reason, the stamp
// rules, and the one conversion to mono8 against an independent BT.601 luma.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "camera_test_util.hpp"
#include "pcvpc/camera/camera_messages.hpp"
#include "pcvpc/camera/exposure.hpp"
#include "pcvpc/camera/frame_source.hpp"
#include "pcvpc/params/params.hpp"

namespace pcvpc::camera {
namespace {

ReceiveClock fakeClock(std::int64_t* now, std::int64_t* mono) {
  return {[now] { return *now; }, [mono] { return *mono; }};
}

std::vector<Frame> readAll(FrameSource& s) {
  std::vector<Frame> out;
  Frame f;
  while (s.read(&f)) out.push_back(f);
  return out;
}

std::string openError(const std::string& spec) {
  std::int64_t now = 0, mono = 0;
  try {
    openFrameSource(SourceRequest{spec}, fakeClock(&now, &mono));
  } catch (const params::ConfigError& e) {
    return e.what();
  }
  return "(opened)";
}

/// Writes `n` frames (colourFrame 0..n-1) as an MJPG AVI at `fps` with OpenCV's FFMPEG writer.
std::string writeVideo(const std::string& path, int n, double fps) {
  cv::VideoWriter w(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps,
                    cv::Size(160, 120));
  EXPECT_TRUE(w.isOpened()) << "OpenCV's FFMPEG writer cannot write " << path;
  for (int i = 0; i < n; ++i) w.write(testing::colourFrame(i));
  w.release();
  return path;
}

/// Index of the written frame that `mono` is closest to (mean absolute difference of the luma),
/// and that difference [DN].
std::pair<int, double> closestFrame(const cv::Mat& mono, int n) {
  int best = -1;
  double best_d = 1e9;
  for (int i = 0; i < n; ++i) {
    const double d = cv::norm(mono, testing::lumaBt601(testing::colourFrame(i)), cv::NORM_L1) /
                     static_cast<double>(mono.total());
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  return {best, best_d};
}

TEST(ImageSources, FolderPlaysImagesInNameOrderAndSkipsOtherFiles) {
  const std::string dir = testing::scratchDir("folder");
  // Written out of order; "c" is a JPEG, "notes.txt" and "calib.yaml" are not images.
  const std::vector<std::string> names{"frame_002.png", "frame_000.png", "frame_001.bmp",
                                       "frame_003.png"};
  const std::vector<int> index{2, 0, 1, 3};
  for (std::size_t i = 0; i < names.size(); ++i) {
    ASSERT_TRUE(cv::imwrite(dir + "/" + names[i], testing::colourFrame(index[i])));
  }
  testing::writeText(dir + "/notes.txt", "not an image\n");
  testing::writeText(dir + "/calib.yaml", "image_width: 160\n");
  std::int64_t now = 5, mono = 7;
  EXPECT_EQ(classifySource(dir), SourceKind::kFolder);
  auto s = openFrameSource(SourceRequest{dir}, fakeClock(&now, &mono));
  EXPECT_EQ(s->kind(), SourceKind::kFolder);
  EXPECT_NE(s->description().find("4 images, 2 other files skipped"), std::string::npos)
      << s->description();
  const std::vector<Frame> frames = readAll(*s);
  ASSERT_EQ(frames.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(frames[i].name, dir + "/frame_00" + std::to_string(i) + (i == 1 ? ".bmp" : ".png"));
    // Lossless files: the decoded frame is the written one, byte for byte.
    EXPECT_EQ(cv::norm(frames[i].image, testing::colourFrame(i), cv::NORM_INF), 0.0);
    EXPECT_EQ(frames[i].receive_utime, 5);
    EXPECT_EQ(frames[i].receive_monotonic_us, 7);
    EXPECT_FALSE(frames[i].buffer_monotonic_us);
  }
  // --loop: back to the first.
  ASSERT_TRUE(s->rewind());
  Frame again;
  ASSERT_TRUE(s->read(&again));
  EXPECT_EQ(again.name, frames[0].name);
}

TEST(ImageSources, OneImageFileIsOneFrame) {
  const std::string dir = testing::scratchDir("one");
  ASSERT_TRUE(cv::imwrite(dir + "/still.png", testing::colourFrame(4)));
  EXPECT_EQ(classifySource(dir + "/still.png"), SourceKind::kImage);
  std::int64_t now = 0, mono = 0;
  auto s = openFrameSource(SourceRequest{dir + "/still.png"}, fakeClock(&now, &mono));
  const std::vector<Frame> frames = readAll(*s);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(cv::norm(frames[0].image, testing::colourFrame(4), cv::NORM_INF), 0.0);
  EXPECT_EQ(s->nominalRateHz(), 0.0);
}

TEST(VideoSources, VideoFileThroughFfmpegDeliversTheFramesInOrderAtItsRate) {
  const std::string dir = testing::scratchDir("video");
  const std::string path = writeVideo(dir + "/clip.avi", 8, 25.0);
  EXPECT_EQ(classifySource(path), SourceKind::kVideo);
  std::int64_t now = 0, mono = 0;
  auto s = openFrameSource(SourceRequest{path}, fakeClock(&now, &mono));
  EXPECT_DOUBLE_EQ(s->nominalRateHz(), 25.0);
  const std::vector<Frame> frames = readAll(*s);
  ASSERT_EQ(frames.size(), 8u);
  for (int i = 0; i < 8; ++i) {
    SCOPED_TRACE(i);
    ASSERT_EQ(frames[i].image.size(), cv::Size(160, 120));
    const auto [closest, mad] = closestFrame(toMono8(frames[i].image), 8);
    EXPECT_EQ(closest, i);
    EXPECT_LT(mad, 4.0) << "mean |luma - written| [DN] after MJPG";
    EXPECT_FALSE(frames[i].buffer_monotonic_us);  // a file's POS_MSEC is no clock
  }
  ASSERT_TRUE(s->rewind());
  Frame first;
  ASSERT_TRUE(s->read(&first));
  EXPECT_EQ(closestFrame(toMono8(first.image), 8).first, 0);
}

TEST(VideoSources, GStreamerFilesrcPipelineDeliversTheFramesInOrder) {
  // Debian's OpenCV 4.6 is built with GStreamer 1.22 (cv::getBuildInformation()); the pipeline
  // needs gstreamer1.0-plugins-base (decodebin, videoconvert, appsink) and -good (avidemux,
  // jpegdec), which ./pcvpc setup installs.
  ASSERT_NE(cv::getBuildInformation().find("GStreamer:                   YES"), std::string::npos)
      << "this OpenCV has no GStreamer backend";
  const std::string dir = testing::scratchDir("gst");
  const std::string path = writeVideo(dir + "/clip.avi", 10, 25.0);
  const std::string spec = "gst:filesrc location=" + path + " ! decodebin ! videoconvert ! appsink";
  EXPECT_EQ(classifySource(spec), SourceKind::kPipeline);
  std::int64_t now = 0, mono = 0;
  auto s = openFrameSource(SourceRequest{spec}, fakeClock(&now, &mono));
  EXPECT_EQ(s->kind(), SourceKind::kPipeline);
  EXPECT_FALSE(s->rewind());  // live: no --loop
  const std::vector<Frame> frames = readAll(*s);
  ASSERT_EQ(frames.size(), 10u);
  for (int i = 0; i < 10; ++i) {
    SCOPED_TRACE(i);
    ASSERT_EQ(frames[i].image.size(), cv::Size(160, 120));
    ASSERT_EQ(frames[i].image.type(), CV_8UC3);
    const auto [closest, mad] = closestFrame(toMono8(frames[i].image), 10);
    EXPECT_EQ(closest, i);
    EXPECT_LT(mad, 4.0);
    // GStreamer's POS_MSEC is the stream position, not a clock: never taken as a buffer time.
    EXPECT_FALSE(frames[i].buffer_monotonic_us);
  }
}

TEST(SourceErrors, SourcesThatCannotBeOpenedSayWhy) {
  const std::string dir = testing::scratchDir("errors");
  testing::writeText(dir + "/notes.txt", "not an image, not a video\n");
  std::filesystem::create_directories(dir + "/empty");
  testing::writeText(dir + "/empty/readme.txt", "no images here\n");
  EXPECT_NE(openError(dir + "/missing.avi").find(dir + "/missing.avi: no such file"),
            std::string::npos);
  EXPECT_NE(openError("/dev/video97")
                .find("/dev/video97: no such file, folder or device (is the "
                      "camera connected?)"),
            std::string::npos);
  EXPECT_NE(openError(dir + "/notes.txt")
                .find("notes.txt: neither an image cv::imread decodes nor a video"),
            std::string::npos)
      << openError(dir + "/notes.txt");
  EXPECT_NE(openError(dir + "/empty")
                .find("empty: no image cv::imread can decode in this folder "
                      "(1 other files)"),
            std::string::npos)
      << openError(dir + "/empty");
  // A character device that is not a capture device.
  EXPECT_EQ(classifySource("/dev/null"), SourceKind::kDevice);
  EXPECT_NE(openError("/dev/null").find("/dev/null: OpenCV's V4L2 backend cannot open"),
            std::string::npos)
      << openError("/dev/null");
  EXPECT_NE(openError("gst:nosuchelement ! appsink").find("GStreamer backend cannot start"),
            std::string::npos);
  EXPECT_NE(openError("gst:videotestsrc ! fakesink").find("must end in appsink"),
            std::string::npos);
  EXPECT_NE(openError("gst:").find("GStreamer backend cannot start"), std::string::npos);
}

TEST(ExposureStamps, FilesFollowStartPlusIndexOverRate) {
  EXPECT_EQ(scheduledUtime(1000000, 0, 30.0), 1000000);
  EXPECT_EQ(scheduledUtime(1000000, 1, 30.0), 1033333);
  EXPECT_EQ(scheduledUtime(1000000, 2, 30.0), 1066667);
  EXPECT_EQ(scheduledUtime(1000000, 30, 30.0), 2000000);
  EXPECT_EQ(scheduledUtime(1000000, 3000, 29.97), 1000000 + 100100100);
}

TEST(ExposureStamps, BufferTimesMoveOntoTheNodeClockElseReceiveTimeMinusOffset) {
  Frame f;
  f.receive_utime = 1700000000000000;   // node clock (message time base)
  f.receive_monotonic_us = 5000000000;  // monotonic at the same instant
  // A V4L2 buffer stamped 12.5 ms before receipt on CLOCK_MONOTONIC.
  f.buffer_monotonic_us = 5000000000 - 12500;
  LiveStamp s = liveExposureUtime(f, 8000);
  EXPECT_EQ(s.source, StampSource::kBufferTime);
  EXPECT_EQ(s.utime, 1700000000000000 - 12500);
  // At the age limit still a buffer time; older, or after receipt: another clock.
  f.buffer_monotonic_us = 5000000000 - kMaxBufferAgeUs;
  EXPECT_EQ(liveExposureUtime(f, 8000).source, StampSource::kBufferTime);
  f.buffer_monotonic_us = 5000000000 - kMaxBufferAgeUs - 1;
  s = liveExposureUtime(f, 8000);
  EXPECT_EQ(s.source, StampSource::kReceiveTime);
  EXPECT_EQ(s.utime, 1700000000000000 - 8000);
  f.buffer_monotonic_us = 5000000000 + 1;
  EXPECT_EQ(liveExposureUtime(f, 8000).source, StampSource::kReceiveTime);
  f.buffer_monotonic_us.reset();
  s = liveExposureUtime(f, 0);
  EXPECT_EQ(s.source, StampSource::kReceiveTime);
  EXPECT_EQ(s.utime, 1700000000000000);
}

TEST(Mono8, ColourFramesConvertToBt601LumaAndGrayStaysAsItIs) {
  const cv::Mat bgr = testing::colourFrame(3);
  const cv::Mat y = toMono8(bgr);
  ASSERT_EQ(y.type(), CV_8UC1);
  EXPECT_LE(testing::maxAbsDiff(y, testing::lumaBt601(bgr)), 1);
  cv::Mat bgra;
  cv::cvtColor(bgr, bgra, cv::COLOR_BGR2BGRA);
  EXPECT_LE(testing::maxAbsDiff(toMono8(bgra), testing::lumaBt601(bgr)), 1);
  const cv::Mat gray = testing::lumaBt601(bgr);
  EXPECT_EQ(cv::norm(toMono8(gray), gray, cv::NORM_INF), 0.0);
  EXPECT_THROW(toMono8(cv::Mat(4, 4, CV_16UC1)), std::invalid_argument);
  EXPECT_THROW(toMono8(cv::Mat(4, 4, CV_8UC2)), std::invalid_argument);
}

TEST(CameraMessage, FrameAndIntrinsicsSurviveEncodeAndDecode) {
  const cv::Mat y = testing::lumaBt601(testing::colourFrame(1));
  model::CameraIntrinsics k;
  k.width_px = 160;
  k.height_px = 120;
  k.fx_px = 141.25;
  k.fy_px = 140.5;
  k.cx_px = 79.25;
  k.cy_px = 60.75;
  k.distortion = {-0.281, 0.0712, 0.00041, -0.00023, -0.0093};
  const image_t m = toImageMessage(y, k, 1234567, 42);
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  image_t d;
  ASSERT_EQ(d.decode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  EXPECT_EQ(d.utime, 1234567);
  EXPECT_EQ(d.seq, 42);
  EXPECT_EQ(d.width, 160);
  EXPECT_EQ(d.height, 120);
  EXPECT_EQ(d.stride, 160);
  EXPECT_EQ(d.format, "mono8");
  EXPECT_EQ(d.fx, 141.25);
  EXPECT_EQ(d.fy, 140.5);
  EXPECT_EQ(d.cx, 79.25);
  EXPECT_EQ(d.cy, 60.75);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(d.distortion[i], k.distortion[i]);
  ASSERT_EQ(d.size, 160 * 120);
  const cv::Mat back = testing::pixels(d);
  EXPECT_EQ(cv::norm(back, y, cv::NORM_INF), 0.0);
  // A view into a larger image (non-contiguous rows) is copied row by row.
  const cv::Mat big = testing::lumaBt601(testing::colourFrame(2, 200, 150));
  const cv::Mat roi = big(cv::Rect(10, 20, 160, 120));
  const image_t r = toImageMessage(roi, k, 1, 0);
  EXPECT_EQ(cv::norm(testing::pixels(r), roi, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace pcvpc::camera
