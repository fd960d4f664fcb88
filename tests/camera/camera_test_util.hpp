#pragma once
// Helpers of the camera tests: scratch folders, distinct colour frames, the luma oracle, and
// calibration files in the forms users have them.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <unistd.h>

#include "pcvpc/image_t.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

namespace pcvpc::camera::testing {

/// Removes the scratch folders when the test binary exits (kept with PCVPC_KEEP_TMP set).
class ScratchDirs {
 public:
  ~ScratchDirs() {
    if (std::getenv("PCVPC_KEEP_TMP") != nullptr) return;
    std::error_code ec;
    for (const std::string& d : dirs_) std::filesystem::remove_all(d, ec);
  }
  void add(const std::string& dir) { dirs_.push_back(dir); }

 private:
  std::vector<std::string> dirs_;
};

/// A fresh folder under the test's temporary directory.
inline std::string scratchDir(const std::string& name) {
  static ScratchDirs dirs;
  const std::string dir =
      ::testing::TempDir() + "pcvpc_camera_" + name + "_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  dirs.add(dir);
  return dir;
}

inline void writeText(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

/// Frame `i`: a colour gradient, a block whose place and colour depend on i, and noise (seeded
/// by i), so that every frame differs from every other in every region.
inline cv::Mat colourFrame(int i, int width = 160, int height = 120) {
  cv::Mat m(height, width, CV_8UC3);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      m.at<cv::Vec3b>(v, u) =
          cv::Vec3b(static_cast<uchar>((u * 255) / width), static_cast<uchar>((v * 255) / height),
                    static_cast<uchar>((37 * i + 60) % 256));
    }
  }
  const int bx = (17 * i) % (width - 40), by = (11 * i) % (height - 30);
  m(cv::Rect(bx, by, 40, 30)).setTo(cv::Scalar((50 * i) % 256, 255 - (30 * i) % 256, 90));
  cv::Mat noise(height, width, CV_8UC3);
  cv::RNG rng(static_cast<std::uint64_t>(1000 + i));
  rng.fill(noise, cv::RNG::UNIFORM, 0, 24);
  m += noise;
  return m;
}

/// The oracle for mono8: ITU-R BT.601 luma Y = 0.299 R + 0.587 G + 0.114 B of a BGR image,
/// computed here in double precision and rounded, independently of cv::cvtColor.
inline cv::Mat lumaBt601(const cv::Mat& bgr) {
  cv::Mat y(bgr.rows, bgr.cols, CV_8UC1);
  for (int v = 0; v < bgr.rows; ++v) {
    for (int u = 0; u < bgr.cols; ++u) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(v, u);
      const double l = 0.114 * p[0] + 0.587 * p[1] + 0.299 * p[2];
      y.at<uchar>(v, u) = static_cast<uchar>(std::lround(std::min(255.0, l)));
    }
  }
  return y;
}

/// Largest absolute pixel difference of two mono8 images of one size.
inline int maxAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  double mx = 0;
  cv::minMaxLoc(d, nullptr, &mx);
  return static_cast<int>(mx);
}

/// The pixels of a mono8 CAMERA message (stride = width), as a read-only view.
inline cv::Mat pixels(const image_t& m) {
  return cv::Mat(m.height, m.width, CV_8UC1, const_cast<std::uint8_t*>(m.data.data()),
                 static_cast<std::size_t>(m.stride));
}

/// A calibration: K, image size and coefficients of one model.
struct TestCalibration {
  int width = 160, height = 120;
  double fx = 141.25, fy = 140.5, cx = 79.25, cy = 60.75;
  std::string model = "plumb_bob";
  std::vector<double> d{-0.281, 0.0712, 0.00041, -0.00023, -0.0093};
};

inline std::string numbers(const std::vector<double>& v) {
  std::ostringstream os;
  os.precision(17);
  for (std::size_t i = 0; i < v.size(); ++i) os << (i ? ", " : "") << v[i];
  return os.str();
}

/// camera_info YAML in the layout ROS's camera_calibration writes (ost.yaml): multi-line flow
/// sequences, "0." for zeros, R identity and P = [K | 0] of a monocular camera; as (key, text)
/// blocks in the file's order, so that a test can replace or drop one.
inline std::vector<std::pair<std::string, std::string>> rosCameraInfoBlocks(
    const TestCalibration& c, const std::string& name = "front") {
  std::ostringstream k, d, p;
  k.precision(17);
  p.precision(17);
  k << "camera_matrix:\n  rows: 3\n  cols: 3\n"
    << "  data: [" << c.fx << ",    0.     , " << c.cx << ",\n"
    << "            0.     , " << c.fy << ", " << c.cy << ",\n"
    << "            0.     ,    0.     ,    1.     ]\n";
  d << "distortion_coefficients:\n  rows: 1\n  cols: " << c.d.size() << "\n"
    << "  data: [" << numbers(c.d) << "]\n";
  p << "projection_matrix:\n  rows: 3\n  cols: 4\n"
    << "  data: [" << c.fx << ", 0., " << c.cx << ", 0.,\n"
    << "         0., " << c.fy << ", " << c.cy << ", 0.,\n"
    << "         0., 0., 1., 0.]\n";
  return {
      {"image_width", "image_width: " + std::to_string(c.width) + "\n"},
      {"image_height", "image_height: " + std::to_string(c.height) + "\n"},
      {"camera_name", "camera_name: " + name + "\n"},
      {"camera_matrix", k.str()},
      {"distortion_model", "distortion_model: " + c.model + "\n"},
      {"distortion_coefficients", d.str()},
      {"rectification_matrix",
       "rectification_matrix:\n  rows: 3\n  cols: 3\n"
       "  data: [1., 0., 0.,\n         0., 1., 0.,\n         0., 0., 1.]\n"},
      {"projection_matrix", p.str()},
  };
}

/// The camera_info text with the block of `key` replaced by `text` ("" drops the key).
inline std::string rosCameraInfo(const TestCalibration& c, const std::string& key = "",
                                 const std::string& text = "") {
  std::string out;
  for (const auto& kv : rosCameraInfoBlocks(c)) out += kv.first == key ? text : kv.second;
  return out;
}

inline std::string writeRosCameraInfo(const std::string& path, const TestCalibration& c) {
  writeText(path, rosCameraInfo(c));
  return path;
}

}  // namespace pcvpc::camera::testing
