#include "pcvpc/camera/calibration.hpp"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <utility>
#include <vector>

#include "pcvpc/params/params.hpp"

namespace pcvpc::camera {
namespace {

using params::ConfigError;

constexpr int kMaxSidePx = 100000;       // CameraIntrinsics' range for width_px, height_px
constexpr double kMaxFocalPx = 1e6;      // CameraIntrinsics' range for fx_px, fy_px
constexpr double kMaxPrincipalPx = 1e6;  // CameraIntrinsics' range for cx_px, cy_px
constexpr double kMaxPlumbBobCoefficient = 100.0;  // CameraIntrinsics' range for distortion
constexpr double kMaxOtherCoefficient = 1e6;       // rational / equidistant: finite and bounded
constexpr double kMaxMatrixEntry = 1e12;           // R, P entries, before their own checks

// "<file>: key '<key>': <problem>", as params::ParamReader words its errors.
[[noreturn]] void fail(const std::string& file, const std::string& key,
                       const std::string& problem) {
  throw ConfigError(file + ": key '" + key + "': " + problem);
}

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

const char* const kModelNames[] = {"plumb_bob", "rational_polynomial", "equidistant"};

DistortionModel modelOf(const std::string& name) {
  if (name == "rational_polynomial") return DistortionModel::kRationalPolynomial;
  if (name == "equidistant") return DistortionModel::kEquidistant;
  return DistortionModel::kPlumbBob;
}

// Fills fx, fy, cx, cy and P = [K | 0] after checking K's form: the camera model has no skew,
// and K's last row must be (0, 0, 1). `key` names K in the file ("camera_matrix.data").
void setCameraMatrix(CameraCalibration* c, const double* K, const std::string& key) {
  const double fx = K[0], skew = K[1], cx = K[2], fy = K[4], cy = K[5];
  if (!(fx > 0.0 && fx <= kMaxFocalPx) || !(fy > 0.0 && fy <= kMaxFocalPx)) {
    fail(c->source, key,
         "focal lengths fx = K[0][0] = " + fmt(fx) + ", fy = K[1][1] = " + fmt(fy) +
             " px: allowed (0, " + fmt(kMaxFocalPx) + "]");
  }
  if (!(std::abs(cx) <= kMaxPrincipalPx) || !(std::abs(cy) <= kMaxPrincipalPx)) {
    fail(c->source, key,
         "principal point cx = K[0][2] = " + fmt(cx) + ", cy = K[1][2] = " + fmt(cy) +
             " px: allowed [-" + fmt(kMaxPrincipalPx) + ", " + fmt(kMaxPrincipalPx) + "]");
  }
  const double tol = 1e-9 * std::max(fx, fy);
  if (std::abs(skew) > tol) {
    fail(c->source, key, "skew K[0][1] = " + fmt(skew) + ": the camera model has none (must be 0)");
  }
  if (std::abs(K[3]) > tol || std::abs(K[6]) > tol || std::abs(K[7]) > tol ||
      std::abs(K[8] - 1.0) > 1e-9) {
    fail(c->source, key,
         "not a camera matrix [fx 0 cx; 0 fy cy; 0 0 1]: K[1][0] = " + fmt(K[3]) + ", K[2] = (" +
             fmt(K[6]) + ", " + fmt(K[7]) + ", " + fmt(K[8]) + ")");
  }
  c->intrinsics.fx_px = fx;
  c->intrinsics.fy_px = fy;
  c->intrinsics.cx_px = cx;
  c->intrinsics.cy_px = cy;
  c->projection.setZero();
  c->projection << fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0;
}

// Fills the coefficients of `model` from `d` (already of the model's length) and the lens of the
// intrinsics (model::withLens). `key` names the coefficients in the file.
void setCoefficients(CameraCalibration* c, DistortionModel model, const std::vector<double>& d,
                     const std::string& key) {
  c->model = model;
  const double max =
      model == DistortionModel::kPlumbBob ? kMaxPlumbBobCoefficient : kMaxOtherCoefficient;
  c->coefficients.fill(0.0);
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (!(std::abs(d[i]) <= max)) {
      fail(c->source, key + "[" + std::to_string(i) + "]",
           "value " + fmt(d[i]) + " out of range [-" + fmt(max) + ", " + fmt(max) + "] (" +
               modelName(model) + ")");
    }
    c->coefficients[i] = d[i];
  }
  c->intrinsics = model::withLens(c->intrinsics, lensModelOf(model), c->coefficients);
}

// --- ROS camera_info (yaml-cpp through params::ParamReader) -----------------------------------

// A camera_info matrix {rows, cols, data} (a missing key is an error when `required`): checks
// that its shape is one of `shapes` (rows, cols) and returns data, row-major. `want` describes
// the allowed shape in an error ("rows: 3, cols: 3").
std::vector<double> readRosMatrix(params::ParamReader& r, const std::string& key,
                                  const std::vector<std::pair<int, int>>& shapes,
                                  const std::string& want, bool required) {
  if (!r.has(key)) {
    if (required) r.fail(key, "missing (camera_info holds it)");
    return {};
  }
  std::vector<double> data;
  r.section(key, [&](params::ParamReader& m) {
    for (const char* k : {"rows", "cols", "data"}) {
      if (!m.has(k)) m.fail(k, "missing (a camera_info matrix is {rows, cols, data})");
    }
    if (m.has("dt")) {
      m.fail("dt",
             "an OpenCV matrix in a file without OpenCV's '%YAML:1.0' first line: add that line "
             "to read it as cv::FileStorage output");
    }
    int rows = 0, cols = 0;
    m.read("rows", rows, 0, 1000);
    m.read("cols", cols, 0, 1000);
    if (std::find(shapes.begin(), shapes.end(), std::make_pair(rows, cols)) == shapes.end()) {
      const bool rows_fit =
          std::any_of(shapes.begin(), shapes.end(), [&](const auto& s) { return s.first == rows; });
      m.fail(rows_fit ? "cols" : "rows", "expected " + want +
                                             ", got rows: " + std::to_string(rows) +
                                             ", cols: " + std::to_string(cols));
    }
    const std::size_t n = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
    m.read("data", data, -kMaxMatrixEntry, kMaxMatrixEntry, n, n);
  });
  return data;
}

// --- OpenCV FileStorage ------------------------------------------------------------------------

int readFsInt(const cv::FileStorage& fs, const std::string& file, const std::string& key, int min,
              int max, bool required, int fallback) {
  const cv::FileNode n = fs[key];
  if (n.empty()) {
    if (required) fail(file, key, "missing (OpenCV's calibration samples write it)");
    return fallback;
  }
  if (!n.isInt())
    fail(file, key,
         "expected an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  const int v = static_cast<int>(n);
  if (v < min || v > max) {
    fail(file, key,
         "value " + std::to_string(v) + " out of range [" + std::to_string(min) + ", " +
             std::to_string(max) + "]");
  }
  return v;
}

cv::Mat readFsMatrix(const cv::FileStorage& fs, const std::string& file, const std::string& key) {
  const cv::FileNode n = fs[key];
  if (n.empty()) fail(file, key, "missing (OpenCV's calibration samples write it)");
  cv::Mat m;
  try {
    n >> m;
  } catch (const cv::Exception& e) {
    fail(file, key, "not an OpenCV matrix (" + e.err + ")");
  }
  if (m.empty() || m.channels() != 1) fail(file, key, "expected a one-channel OpenCV matrix");
  cv::Mat d;
  m.convertTo(d, CV_64F);
  for (int i = 0; i < d.rows; ++i) {
    for (int j = 0; j < d.cols; ++j) {
      if (!std::isfinite(d.at<double>(i, j))) {
        fail(file, key,
             "element (" + std::to_string(i) + ", " + std::to_string(j) + ") is not finite");
      }
    }
  }
  return d;
}

bool endsWith(std::string s, const std::string& suffix) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char ch) { return std::tolower(ch); });
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

const char* modelName(DistortionModel model) { return kModelNames[static_cast<int>(model)]; }

int coefficientCount(DistortionModel model) {
  switch (model) {
    case DistortionModel::kPlumbBob:
      return 5;
    case DistortionModel::kRationalPolynomial:
      return 8;
    case DistortionModel::kEquidistant:
      return 4;
  }
  return 0;
}

CameraCalibration loadRosCameraInfo(const std::string& path) {
  params::ParamReader r = params::ParamReader::fromFile(path);
  CameraCalibration c;
  c.source = path;
  c.format = "ROS camera_info";
  for (const char* key : {"image_width", "image_height", "camera_matrix", "distortion_model",
                          "distortion_coefficients"}) {
    if (!r.has(key)) r.fail(key, "missing (camera_info holds it)");
  }
  r.read("image_width", c.intrinsics.width_px, 1, kMaxSidePx);
  r.read("image_height", c.intrinsics.height_px, 1, kMaxSidePx);
  r.read("camera_name", c.camera_name);
  std::string model = "plumb_bob";
  r.read("distortion_model", model, {kModelNames[0], kModelNames[1], kModelNames[2]});
  const DistortionModel m = modelOf(model);

  const std::vector<double> K =
      readRosMatrix(r, "camera_matrix", {{3, 3}}, "rows: 3, cols: 3", true);
  setCameraMatrix(&c, K.data(), "camera_matrix.data");
  // One row, as camera_calibration writes it, or one column.
  const int n = coefficientCount(m);
  const std::vector<double> D = readRosMatrix(r, "distortion_coefficients", {{1, n}, {n, 1}},
                                              "rows: 1, cols: " + std::to_string(n) + " (" + model +
                                                  " has " + std::to_string(n) + " coefficients)",
                                              true);
  setCoefficients(&c, m, D, "distortion_coefficients.data");
  const std::vector<double> R =
      readRosMatrix(r, "rectification_matrix", {{3, 3}}, "rows: 3, cols: 3", false);
  if (!R.empty()) {
    c.rectification = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(R.data());
    const double err = (c.rectification * c.rectification.transpose() - Eigen::Matrix3d::Identity())
                           .cwiseAbs()
                           .maxCoeff();
    if (err > 1e-6 || c.rectification.determinant() < 0.0) {
      r.fail("rectification_matrix.data", "not a rotation (R Rᵀ differs from I by " + fmt(err) +
                                              ", det " + fmt(c.rectification.determinant()) + ")");
    }
  }
  const std::vector<double> P =
      readRosMatrix(r, "projection_matrix", {{3, 4}}, "rows: 3, cols: 4", false);
  if (!P.empty()) {
    c.projection = Eigen::Map<const Eigen::Matrix<double, 3, 4, Eigen::RowMajor>>(P.data());
  }
  r.finish();
  return c;
}

CameraCalibration loadOpenCvCalibration(const std::string& path) {
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) throw ConfigError(path + ": cannot open file");
  } catch (const cv::Exception& e) {
    throw ConfigError(path + ": cv::FileStorage cannot parse it (" + e.err + ")");
  }
  CameraCalibration c;
  c.source = path;
  c.format = "OpenCV FileStorage";
  c.intrinsics.width_px = readFsInt(fs, path, "image_width", 1, kMaxSidePx, true, 0);
  c.intrinsics.height_px = readFsInt(fs, path, "image_height", 1, kMaxSidePx, true, 0);
  const bool fisheye = readFsInt(fs, path, "fisheye_model", 0, 1, false, 0) == 1;

  const cv::Mat K = readFsMatrix(fs, path, "camera_matrix");
  if (K.rows != 3 || K.cols != 3) {
    fail(path, "camera_matrix",
         "expected a 3x3 matrix, got " + std::to_string(K.rows) + "x" + std::to_string(K.cols));
  }
  setCameraMatrix(&c, K.ptr<double>(0), "camera_matrix");

  const cv::Mat D = readFsMatrix(fs, path, "distortion_coefficients");
  const int n = static_cast<int>(D.total());
  if (D.rows != 1 && D.cols != 1) {
    fail(path, "distortion_coefficients",
         "expected a vector (one row or one column), got " + std::to_string(D.rows) + "x" +
             std::to_string(D.cols));
  }
  std::vector<double> d(D.begin<double>(), D.end<double>());
  DistortionModel model = DistortionModel::kPlumbBob;
  if (fisheye) {
    if (n != 4) {
      fail(path, "distortion_coefficients",
           "fisheye_model 1 (equidistant) has 4 coefficients k1..k4, got " + std::to_string(n));
    }
    model = DistortionModel::kEquidistant;
  } else if (n == 4 || n == 5) {
    d.resize(5, 0.0);  // OpenCV's 4-coefficient form: k3 = 0
  } else if (n == 8) {
    model = DistortionModel::kRationalPolynomial;
  } else {
    fail(path, "distortion_coefficients",
         "expected 4 or 5 (plumb_bob) or 8 (rational_polynomial) coefficients, got " +
             std::to_string(n) +
             (n == 12 || n == 14 ? " (the thin-prism and tilted models are not supported)" : ""));
  }
  setCoefficients(&c, model, d, "distortion_coefficients");
  return c;
}

CameraCalibration loadCalibration(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open file");
  bool opencv = endsWith(path, ".xml") || endsWith(path, ".json");
  std::string line;
  while (!opencv && std::getline(in, line)) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos) continue;
    // OpenCV's YAML writer always starts with "%YAML:1.0" (a form yaml-cpp does not read);
    // camera_info files start with their first key.
    opencv = line.compare(first, 7, "%YAML:1") == 0 || line.compare(first, 5, "<?xml") == 0 ||
             line[first] == '{';
    break;
  }
  return opencv ? loadOpenCvCalibration(path) : loadRosCameraInfo(path);
}

model::LensModel lensModelOf(DistortionModel model) {
  switch (model) {
    case DistortionModel::kRationalPolynomial:
      return model::LensModel::kRationalPolynomial;
    case DistortionModel::kEquidistant:
      return model::LensModel::kEquidistant;
    case DistortionModel::kPlumbBob:
      break;
  }
  return model::LensModel::kPlumbBob;
}

const model::CameraIntrinsics& plumbBobIntrinsics(const CameraCalibration& calibration,
                                                  const std::string& why) {
  if (calibration.model != DistortionModel::kPlumbBob) {
    throw ConfigError(calibration.source + ": distortion model '" + modelName(calibration.model) +
                      "': " + why);
  }
  return calibration.intrinsics;
}

}  // namespace pcvpc::camera
