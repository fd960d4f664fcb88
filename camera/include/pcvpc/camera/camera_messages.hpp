#pragma once
/// @file
/// The camera node's one conversion: a captured frame into a CAMERA message (image_t, mono8,
/// with the calibration's K and plumb-bob coefficients).

#include <opencv2/core.hpp>

#include <cstdint>

#include "pcvpc/image_t.hpp"
#include "pcvpc/model/camera.hpp"

namespace pcvpc::camera {

/// `frame` as 8-bit gray: a one-channel 8-bit frame as it is; BGR or BGRA through cv::cvtColor
/// (ITU-R BT.601 luma, OpenCV's). Throws std::invalid_argument for any other type.
cv::Mat toMono8(const cv::Mat& frame);

/// CAMERA's lens fields from `k`: distortion_model, distortion_ext[8] (the model's coefficients in
/// OpenCV order) and distortion[5] (the plumb-bob coefficients; zero for the other models).
void fillLens(const model::CameraIntrinsics& k, image_t* m);

/// CAMERA message of a mono8 frame: width, height, stride = width, format "mono8", K and
/// lens from `k` (fillLens), utime [us] and seq; flight_id is left 0 for the runner's
/// FlightStampingPublisher. Throws std::invalid_argument when `mono8` is not CV_8UC1.
image_t toImageMessage(const cv::Mat& mono8, const model::CameraIntrinsics& k, std::int64_t utime,
                       std::int64_t seq);

}  // namespace pcvpc::camera
