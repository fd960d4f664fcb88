#include "pcvpc/camera/camera_messages.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <stdexcept>
#include <string>

namespace pcvpc::camera {

cv::Mat toMono8(const cv::Mat& frame) {
  if (frame.depth() != CV_8U) {
    throw std::invalid_argument("frame of OpenCV depth " + std::to_string(frame.depth()) +
                                ": 8 bits per channel expected (CAMERA is mono8)");
  }
  switch (frame.channels()) {
    case 1:
      return frame;
    case 3: {
      cv::Mat gray;
      cv::cvtColor(frame, gray, cv::COLOR_BGR2GRAY);
      return gray;
    }
    case 4: {
      cv::Mat gray;
      cv::cvtColor(frame, gray, cv::COLOR_BGRA2GRAY);
      return gray;
    }
    default:
      throw std::invalid_argument("frame with " + std::to_string(frame.channels()) +
                                  " channels: gray, BGR or BGRA expected");
  }
}

void fillLens(const model::CameraIntrinsics& k, image_t* m) {
  const model::LensModel lens = model::lensModelOf(k);
  const std::array<double, 8> c = model::lensCoefficients(k);
  m->distortion_model = static_cast<std::int8_t>(lens);  // LensModel's values are image_t's
  for (int i = 0; i < 5; ++i)
    m->distortion[i] = lens == model::LensModel::kPlumbBob ? c[static_cast<std::size_t>(i)] : 0.0;
  for (int i = 0; i < 8; ++i) m->distortion_ext[i] = c[static_cast<std::size_t>(i)];
}

image_t toImageMessage(const cv::Mat& mono8, const model::CameraIntrinsics& k, std::int64_t utime,
                       std::int64_t seq) {
  if (mono8.type() != CV_8UC1) throw std::invalid_argument("toImageMessage: CV_8UC1 expected");
  image_t m{};
  m.utime = utime;
  m.flight_id = 0;
  m.seq = seq;
  m.width = mono8.cols;
  m.height = mono8.rows;
  m.stride = mono8.cols;
  m.format = "mono8";
  m.fx = k.fx_px;
  m.fy = k.fy_px;
  m.cx = k.cx_px;
  m.cy = k.cy_px;
  fillLens(k, &m);
  m.size = mono8.cols * mono8.rows;
  m.data.resize(static_cast<std::size_t>(m.size));
  for (int v = 0; v < mono8.rows; ++v) {
    const auto* row = mono8.ptr<std::uint8_t>(v);
    std::copy(row, row + mono8.cols, m.data.begin() + static_cast<std::ptrdiff_t>(v) * mono8.cols);
  }
  return m;
}

}  // namespace pcvpc::camera
