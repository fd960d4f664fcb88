#pragma once
/// @file
/// Camera calibration files as users keep them, read into the project's camera model:
///
/// - ROS `camera_info` YAML, as `camera_calibration` writes it and `camera_info_manager` reads it
///   (image_width, image_height, camera_name, camera_matrix {rows, cols, data}, distortion_model,
///   distortion_coefficients {rows, cols, data}, rectification_matrix, projection_matrix). Parsed
///   with yaml-cpp through params::ParamReader, so that every error names the file and the dotted
///   key, and a key camera_info does not define is an error (the set is small and fixed).
/// - OpenCV `cv::FileStorage` output (YAML with its `%YAML:1.0` header, XML or JSON) of OpenCV's
///   calibration samples: image_width, image_height, camera_matrix, distortion_coefficients and,
///   from the tutorial sample's fisheye mode, fisheye_model (1: equidistant). Parsed with
///   cv::FileStorage. Those files also hold the record of the calibration run (nframes, board
///   size, flags, reprojection errors, extrinsics, image points); those keys are not read.
///
/// A small library of its own (no capture, no LCM): the sim, estimator and controller can read a
/// vehicle's calibration with it without depending on video capture.

#include <Eigen/Core>
#include <array>
#include <string>

#include "pcvpc/model/camera.hpp"

namespace pcvpc::camera {

/// Lens distortion models, named as ROS camera_info's distortion_model names them; coefficients in
/// the order OpenCV's functions take them.
enum class DistortionModel {
  kPlumbBob,            ///< k1 k2 p1 p2 k3 (Brown–Conrady; cv::projectPoints, 5 coefficients)
  kRationalPolynomial,  ///< k1 k2 p1 p2 k3 k4 k5 k6 (cv::projectPoints with 8 coefficients)
  kEquidistant,         ///< k1 k2 k3 k4 (Kannala–Brandt; cv::fisheye, 4 coefficients)
};

/// "plumb_bob", "rational_polynomial", "equidistant".
const char* modelName(DistortionModel model);
/// Coefficients of the model: 5, 8, 4.
int coefficientCount(DistortionModel model);

/// One camera's calibration as read from a file.
struct CameraCalibration {
  std::string source;       ///< the file it was read from (named in every later error)
  std::string format;       ///< "ROS camera_info" or "OpenCV FileStorage"
  std::string camera_name;  ///< camera_info's camera_name; empty when the file has none
  /// K, the image size and the lens (model::withLens: `distortion` holds the plumb-bob
  /// coefficients, `distortion_ext` those of the other models; the unused array is zero).
  model::CameraIntrinsics intrinsics;
  DistortionModel model = DistortionModel::kPlumbBob;
  /// The model's coefficients in OpenCV order; the first coefficientCount(model) are used, the
  /// rest are zero.
  std::array<double, 8> coefficients{};
  /// camera_info's R (rectification; identity for a monocular camera and for OpenCV files).
  Eigen::Matrix3d rectification = Eigen::Matrix3d::Identity();
  /// camera_info's P (3×4 projection of the rectified image); [K | 0] for OpenCV files and
  /// camera_info files without it.
  Eigen::Matrix<double, 3, 4> projection = Eigen::Matrix<double, 3, 4>::Zero();

  int coefficientCount() const { return camera::coefficientCount(model); }
};

/// Reads `path` as OpenCV FileStorage output when it is XML, JSON or YAML with OpenCV's
/// `%YAML:1.0` header line, else as ROS camera_info. Throws params::ConfigError
/// "<file>: key '<key>': <problem>" for a missing, mis-sized or out-of-range key, and naming the
/// file for one that cannot be read or parsed.
CameraCalibration loadCalibration(const std::string& path);
/// Reads `path` as ROS camera_info YAML (see the file comment); throws as loadCalibration.
CameraCalibration loadRosCameraInfo(const std::string& path);
/// Reads `path` with cv::FileStorage as OpenCV calibration output; throws as loadCalibration.
CameraCalibration loadOpenCvCalibration(const std::string& path);

/// The camera model's name for the same lens.
model::LensModel lensModelOf(DistortionModel model);

/// The intrinsics with their plumb-bob coefficients, for a consumer that carries only that model. Throws params::ConfigError "<file>: distortion model '<name>': <why>"
/// for another model; `why` says what cannot carry it.
const model::CameraIntrinsics& plumbBobIntrinsics(const CameraCalibration& calibration,
                                                  const std::string& why);

}  // namespace pcvpc::camera
