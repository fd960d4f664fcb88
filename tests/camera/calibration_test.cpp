// Calibration files as users have them: ROS camera_info as camera_calibration writes it and
// OpenCV FileStorage output as OpenCV's calibration samples write it load to the same camera;
// every distortion model keeps its coefficients in OpenCV's order; loaded plumb-bob intrinsics
// project like cv::projectPoints; missing or mis-sized keys are exit-2 errors naming file and key.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "camera_test_util.hpp"
#include "pcvpc/camera/calibration.hpp"
#include "pcvpc/model/camera.hpp"
#include "pcvpc/params/params.hpp"

namespace pcvpc::camera {
namespace {

using testing::TestCalibration;

cv::Mat kOf(const TestCalibration& c) {
  return (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
}

/// OpenCV FileStorage output as samples/cpp/calibration.cpp and the calibration tutorial write
/// it: the calibration with the record of its run around it. `fisheye` writes the tutorial's
/// fisheye_model key (-1: the key is left out, as calibration.cpp does).
std::string writeOpenCvCalibration(const std::string& path, const TestCalibration& c,
                                   int fisheye = -1, bool column = true) {
  cv::FileStorage fs(path, cv::FileStorage::WRITE);
  fs << "calibration_time"
     << "Thu Mar  7 10:00:00 2024";
  fs << "nframes" << 24;
  fs << "image_width" << c.width;
  fs << "image_height" << c.height;
  fs << "board_width" << 9;
  fs << "board_height" << 6;
  fs << "square_size" << 0.025;
  fs << "flags" << 0;
  if (fisheye >= 0) fs << "fisheye_model" << fisheye;
  fs << "camera_matrix" << kOf(c);
  const cv::Mat d = cv::Mat(c.d, true);  // n×1, as calibrateCamera returns it
  fs << "distortion_coefficients" << (column ? d : cv::Mat(d.t()));
  fs << "avg_reprojection_error" << 0.213;
  fs << "per_view_reprojection_errors" << cv::Mat(std::vector<double>{0.2, 0.22, 0.19});
  fs << "extrinsic_parameters" << cv::Mat::zeros(3, 6, CV_64F);
  fs.release();
  return path;
}

void expectSameCamera(const CameraCalibration& a, const TestCalibration& c) {
  EXPECT_EQ(a.intrinsics.width_px, c.width);
  EXPECT_EQ(a.intrinsics.height_px, c.height);
  EXPECT_DOUBLE_EQ(a.intrinsics.fx_px, c.fx);
  EXPECT_DOUBLE_EQ(a.intrinsics.fy_px, c.fy);
  EXPECT_DOUBLE_EQ(a.intrinsics.cx_px, c.cx);
  EXPECT_DOUBLE_EQ(a.intrinsics.cy_px, c.cy);
  EXPECT_EQ(modelName(a.model), c.model);
  ASSERT_EQ(a.coefficientCount(), static_cast<int>(c.d.size()));
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_DOUBLE_EQ(a.coefficients[i], i < c.d.size() ? c.d[i] : 0.0) << "coefficient " << i;
  }
}

std::string configError(const std::string& path) {
  try {
    loadCalibration(path);
  } catch (const params::ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(CameraInfo, FileAsRosCameraCalibrationWritesItLoads) {
  const std::string dir = testing::scratchDir("ros");
  const TestCalibration c;
  const CameraCalibration a = loadCalibration(testing::writeRosCameraInfo(dir + "/ost.yaml", c));
  EXPECT_EQ(a.format, "ROS camera_info");
  EXPECT_EQ(a.camera_name, "front");
  EXPECT_EQ(a.source, dir + "/ost.yaml");
  expectSameCamera(a, c);
  for (int i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(a.intrinsics.distortion[i], c.d[i]);
  EXPECT_TRUE(a.rectification.isIdentity(0.0));
  Eigen::Matrix<double, 3, 4> P;
  P << c.fx, 0, c.cx, 0, 0, c.fy, c.cy, 0, 0, 0, 1, 0;
  EXPECT_TRUE(a.projection.isApprox(P, 0.0)) << a.projection;
}

TEST(OpenCvCalibration, FileStorageOutputLoadsToTheSameIntrinsicsAsCameraInfo) {
  const std::string dir = testing::scratchDir("opencv");
  const TestCalibration c;
  const CameraCalibration ros = loadCalibration(testing::writeRosCameraInfo(dir + "/ost.yaml", c));
  // YAML (with OpenCV's %YAML:1.0 line), XML and JSON: cv::FileStorage chooses by extension.
  for (const std::string name : {"camera.yml", "camera.xml", "camera.json"}) {
    SCOPED_TRACE(name);
    const CameraCalibration cv_cal = loadCalibration(writeOpenCvCalibration(dir + "/" + name, c));
    EXPECT_EQ(cv_cal.format, "OpenCV FileStorage");
    expectSameCamera(cv_cal, c);
    EXPECT_EQ(cv_cal.intrinsics.fx_px, ros.intrinsics.fx_px);
    EXPECT_EQ(cv_cal.intrinsics.cy_px, ros.intrinsics.cy_px);
    EXPECT_EQ(cv_cal.intrinsics.distortion, ros.intrinsics.distortion);
    EXPECT_TRUE(cv_cal.projection.isApprox(ros.projection, 0.0));
    EXPECT_TRUE(cv_cal.rectification.isIdentity(0.0));
  }
  // The coefficients as one row load the same.
  expectSameCamera(loadCalibration(writeOpenCvCalibration(dir + "/row.yml", c, -1, false)), c);
}

TEST(DistortionModels, EachModelKeepsItsCoefficientsInOpenCvOrder) {
  const std::string dir = testing::scratchDir("models");
  TestCalibration plumb;
  TestCalibration rational;
  rational.model = "rational_polynomial";
  rational.d = {0.61, -0.43, 0.0011, -0.0007, 0.052, 0.98, -0.25, 0.17};
  TestCalibration equidistant;
  equidistant.model = "equidistant";
  equidistant.d = {-0.013, 0.0021, -0.0041, 0.00077};
  int n = 0;
  for (const TestCalibration& c : {plumb, rational, equidistant}) {
    SCOPED_TRACE(c.model);
    const CameraCalibration a =
        loadCalibration(testing::writeRosCameraInfo(dir + "/" + c.model + ".yaml", c));
    expectSameCamera(a, c);
    // The intrinsics carry the lens: the model, and its coefficients in `distortion` (plumb-bob)
    // or `distortion_ext` (the others), the unused array zero.
    EXPECT_EQ(a.intrinsics.distortion_model, c.model);
    for (std::size_t i = 0; i < 8; ++i) {
      const double want = i < c.d.size() ? c.d[i] : 0.0;
      if (c.model == "plumb_bob") {
        if (i < 5) EXPECT_EQ(a.intrinsics.distortion[i], want);
        EXPECT_EQ(a.intrinsics.distortion_ext[i], 0.0);
      } else {
        EXPECT_EQ(a.intrinsics.distortion_ext[i], want);
        if (i < 5) EXPECT_EQ(a.intrinsics.distortion[i], 0.0);
      }
    }
    ++n;
  }
  EXPECT_EQ(n, 3);
  // OpenCV files: 8 coefficients are the rational model; the tutorial's fisheye_model 1 with 4
  // coefficients is equidistant; 4 coefficients without it are plumb-bob with k3 = 0.
  expectSameCamera(loadCalibration(writeOpenCvCalibration(dir + "/r.yml", rational)), rational);
  expectSameCamera(loadCalibration(writeOpenCvCalibration(dir + "/f.yml", equidistant, 1)),
                   equidistant);
  TestCalibration four = plumb;
  four.d = {-0.2, 0.05, 0.001, 0.002};
  TestCalibration four_as_five = four;
  four_as_five.d.push_back(0.0);
  expectSameCamera(loadCalibration(writeOpenCvCalibration(dir + "/4.yml", four, 0)), four_as_five);
}

TEST(CalibrationProjection, PlumbBobIntrinsicsProjectLikeCvProjectPoints) {
  const std::string dir = testing::scratchDir("project");
  TestCalibration c;
  c.width = 640;
  c.height = 480;
  c.fx = 268.5;
  c.fy = 270.25;
  c.cx = 319.5;
  c.cy = 241.0;
  c.d = {-0.28, 0.07, 0.0012, -0.0009, -0.011};
  for (const std::string file : {"ost.yaml", "cv.yml"}) {
    SCOPED_TRACE(file);
    const std::string path = file == "ost.yaml" ? testing::writeRosCameraInfo(dir + "/" + file, c)
                                                : writeOpenCvCalibration(dir + "/" + file, c);
    const model::PinholeCamera cam(loadCalibration(path).intrinsics);
    std::vector<cv::Point3d> points;
    for (double x = -1.0; x <= 1.0; x += 0.25) {
      for (double y = -0.75; y <= 0.75; y += 0.25) points.emplace_back(x * 3.0, y * 3.0, 3.0);
    }
    // OpenCV's projection with the matrix and coefficients as written, independently of the
    // loader and of model::PinholeCamera.
    std::vector<cv::Point2d> expected;
    cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), kOf(c), c.d, expected);
    double worst = 0.0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      model::Vec2 px;
      ASSERT_TRUE(cam.project(model::Vec3(points[i].x, points[i].y, points[i].z), &px));
      worst = std::max(worst, std::hypot(px.x() - expected[i].x, px.y() - expected[i].y));
    }
    EXPECT_LT(worst, 1e-9) << "px";
  }
}

TEST(CalibrationProjection, OtherModelsProjectThroughOpenCvLikeTheFilesCoefficients) {
  const std::string dir = testing::scratchDir("project_other");
  TestCalibration rational;
  rational.model = "rational_polynomial";
  rational.d = {0.61, -0.43, 0.0011, -0.0007, 0.052, 0.98, -0.25, 0.17};
  TestCalibration fisheye;
  fisheye.model = "equidistant";
  fisheye.d = {-0.013, 0.0021, -0.0041, 0.00077};
  const std::vector<cv::Point3d> points{{0.1, 0.2, 1.0}, {-0.8, 0.5, 1.0}, {0.9, -0.6, 1.0}};
  for (const TestCalibration& c : {rational, fisheye}) {
    SCOPED_TRACE(c.model);
    const CameraCalibration a =
        loadCalibration(testing::writeRosCameraInfo(dir + "/" + c.model + ".yaml", c));
    const cv::Mat K = (cv::Mat_<double>(3, 3) << a.intrinsics.fx_px, 0, a.intrinsics.cx_px, 0,
                       a.intrinsics.fy_px, a.intrinsics.cy_px, 0, 0, 1);
    const std::vector<double> loaded(a.coefficients.begin(),
                                     a.coefficients.begin() + a.coefficientCount());
    std::vector<cv::Point2d> got, want;
    if (a.model == DistortionModel::kEquidistant) {
      cv::fisheye::projectPoints(points, got, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, loaded);
      cv::fisheye::projectPoints(points, want, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), kOf(c), c.d);
    } else {
      cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, loaded, got);
      cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), kOf(c), c.d, want);
    }
    ASSERT_EQ(got.size(), want.size());
    for (std::size_t i = 0; i < got.size(); ++i) {
      EXPECT_EQ(got[i].x, want[i].x);
      EXPECT_EQ(got[i].y, want[i].y);
    }
    // The distortion changes the projection (else the comparison above could not fail).
    std::vector<cv::Point2d> pinhole;
    cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, cv::noArray(), pinhole);
    EXPECT_GT(std::hypot(pinhole[1].x - want[1].x, pinhole[1].y - want[1].y), 1.0);
  }
}

struct BadFile {
  const char* what;
  std::string key;     // the block replaced ("" : appended)
  std::string text;    // its replacement
  std::string expect;  // the error must contain this
};

TEST(CalibrationErrors, MissingOrMisSizedCameraInfoKeysNameFileAndKey) {
  const std::string dir = testing::scratchDir("bad_ros");
  const TestCalibration c;
  const std::string data9 = "  data: [141.25, 0., 79.25, 0., 140.5, 60.75, 0., 0., 1.]\n";
  const std::vector<BadFile> cases = {
      {"no width", "image_width", "", "key 'image_width': missing"},
      {"no height", "image_height", "", "key 'image_height': missing"},
      {"no K", "camera_matrix", "", "key 'camera_matrix': missing"},
      {"no model", "distortion_model", "", "key 'distortion_model': missing"},
      {"no D", "distortion_coefficients", "", "key 'distortion_coefficients': missing"},
      {"K 2 rows", "camera_matrix", "camera_matrix:\n  rows: 2\n  cols: 3\n" + data9,
       "key 'camera_matrix.rows': expected rows: 3, cols: 3"},
      {"K without data", "camera_matrix", "camera_matrix:\n  rows: 3\n  cols: 3\n",
       "key 'camera_matrix.data': missing"},
      {"K 8 numbers", "camera_matrix",
       "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [1., 0., 2., 0., 1., 2., 0., 0.]\n",
       "key 'camera_matrix.data': expected a list of 9"},
      {"K skew", "camera_matrix",
       "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [141.25, 0.5, 79.25, 0., 140.5, 60.75, 0., "
       "0., 1.]\n",
       "key 'camera_matrix.data': skew"},
      {"K fx <= 0", "camera_matrix",
       "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [-141.25, 0., 79.25, 0., 140.5, 60.75, 0., "
       "0., 1.]\n",
       "key 'camera_matrix.data': focal lengths"},
      {"D cols 4", "distortion_coefficients",
       "distortion_coefficients:\n  rows: 1\n  cols: 4\n  data: [0.1, 0.2, 0.3, 0.4]\n",
       "key 'distortion_coefficients.cols': expected rows: 1, cols: 5 (plumb_bob has 5"},
      {"D 4 numbers", "distortion_coefficients",
       "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0.1, 0.2, 0.3, 0.4]\n",
       "key 'distortion_coefficients.data': expected a list of 5"},
      {"D not a number", "distortion_coefficients",
       "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0.1, x, 0.3, 0.4, 0.]\n",
       "key 'distortion_coefficients.data[1]': expected a number"},
      {"model fisheye", "distortion_model", "distortion_model: fisheye\n",
       "key 'distortion_model': value 'fisheye' not one of {plumb_bob, rational_polynomial, "
       "equidistant}"},
      {"P 3x3", "projection_matrix", "projection_matrix:\n  rows: 3\n  cols: 3\n" + data9,
       "key 'projection_matrix.cols': expected rows: 3, cols: 4"},
      {"R not a rotation", "rectification_matrix",
       "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [2., 0., 0., 0., 1., 0., 0., 0., "
       "1.]\n",
       "key 'rectification_matrix.data': not a rotation"},
      {"unknown key", "camera_name", "camera_name: front\nbinning_x: 2\n",
       "key 'binning_x': unknown key"},
      {"OpenCV matrix without header", "camera_matrix",
       "camera_matrix: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n" + data9,
       "key 'camera_matrix.dt': an OpenCV matrix in a file without OpenCV's '%YAML:1.0'"},
  };
  for (const BadFile& b : cases) {
    SCOPED_TRACE(b.what);
    const std::string path = dir + "/bad.yaml";
    testing::writeText(path, testing::rosCameraInfo(c, b.key, b.text));
    const std::string err = configError(path);
    EXPECT_NE(err.find(path + ": "), std::string::npos) << err;
    EXPECT_NE(err.find(b.expect), std::string::npos) << err;
  }
  // The right coefficient count for the model is what counts: 8 for rational_polynomial.
  TestCalibration rational = c;
  rational.model = "rational_polynomial";
  testing::writeRosCameraInfo(dir + "/r.yaml", rational);
  EXPECT_NE(configError(dir + "/r.yaml")
                .find("key 'distortion_coefficients.cols': expected rows: 1, cols: 8 "
                      "(rational_polynomial has 8 coefficients)"),
            std::string::npos)
      << configError(dir + "/r.yaml");
}

TEST(CalibrationErrors, MissingOrMisSizedOpenCvKeysNameFileAndKey) {
  const std::string dir = testing::scratchDir("bad_cv");
  const TestCalibration c;
  auto write = [&](const std::function<void(cv::FileStorage&)>& body) {
    const std::string path = dir + "/bad.yml";
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    body(fs);
    fs.release();
    return path;
  };
  const cv::Mat K = kOf(c);
  const cv::Mat D = cv::Mat(c.d, true);
  struct Case {
    const char* what;
    std::function<void(cv::FileStorage&)> body;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {"no width",
       [&](cv::FileStorage& fs) {
         fs << "image_height" << 120 << "camera_matrix" << K << "distortion_coefficients" << D;
       },
       "key 'image_width': missing"},
      {"width a string",
       [&](cv::FileStorage& fs) {
         fs << "image_width"
            << "wide"
            << "image_height" << 120 << "camera_matrix" << K << "distortion_coefficients" << D;
       },
       "key 'image_width': expected an integer"},
      {"no K",
       [&](cv::FileStorage& fs) {
         fs << "image_width" << 160 << "image_height" << 120 << "distortion_coefficients" << D;
       },
       "key 'camera_matrix': missing"},
      {"K 3x4",
       [&](cv::FileStorage& fs) {
         fs << "image_width" << 160 << "image_height" << 120 << "camera_matrix"
            << cv::Mat::eye(3, 4, CV_64F) << "distortion_coefficients" << D;
       },
       "key 'camera_matrix': expected a 3x3 matrix, got 3x4"},
      {"K a number",
       [&](cv::FileStorage& fs) {
         fs << "image_width" << 160 << "image_height" << 120 << "camera_matrix" << 5
            << "distortion_coefficients" << D;
       },
       "key 'camera_matrix':"},
      {"no D",
       [&](cv::FileStorage& fs) {
         fs << "image_width" << 160 << "image_height" << 120 << "camera_matrix" << K;
       },
       "key 'distortion_coefficients': missing"},
      {"D 6",
       [&](cv::FileStorage& fs) {
         fs << "image_width" << 160 << "image_height" << 120 << "camera_matrix" << K
            << "distortion_coefficients" << cv::Mat::zeros(6, 1, CV_64F);
       },
       "key 'distortion_coefficients': expected 4 or 5 (plumb_bob) or 8 (rational_polynomial) "
       "coefficients, got 6"},
      {"D 2x5",
       [&](cv::FileStorage& fs) {
         fs << "image_width" << 160 << "image_height" << 120 << "camera_matrix" << K
            << "distortion_coefficients" << cv::Mat::zeros(2, 5, CV_64F);
       },
       "key 'distortion_coefficients': expected a vector"},
      {"fisheye with 5",
       [&](cv::FileStorage& fs) {
         fs << "image_width" << 160 << "image_height" << 120 << "fisheye_model" << 1
            << "camera_matrix" << K << "distortion_coefficients" << D;
       },
       "key 'distortion_coefficients': fisheye_model 1 (equidistant) has 4 coefficients"},
      {"fisheye 2",
       [&](cv::FileStorage& fs) {
         fs << "image_width" << 160 << "image_height" << 120 << "fisheye_model" << 2
            << "camera_matrix" << K << "distortion_coefficients" << D;
       },
       "key 'fisheye_model': value 2 out of range [0, 1]"},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.what);
    const std::string path = write(k.body);
    const std::string err = configError(path);
    EXPECT_NE(err.find(path + ": "), std::string::npos) << err;
    EXPECT_NE(err.find(k.expect), std::string::npos) << err;
  }
  // Not a file, and a file cv::FileStorage cannot parse: the file is named.
  EXPECT_NE(configError(dir + "/none.yaml").find(dir + "/none.yaml: cannot open file"),
            std::string::npos);
  testing::writeText(dir + "/broken.yml", "%YAML:1.0\n---\ncamera_matrix: [1, 2\n");
  EXPECT_NE(configError(dir + "/broken.yml").find(dir + "/broken.yml: "), std::string::npos)
      << configError(dir + "/broken.yml");
}

TEST(CalibrationErrors, ABadCalibrationExitsTwoThroughRunOrExit2) {
  const std::string dir = testing::scratchDir("exit2");
  testing::writeText(dir + "/bad.yaml", testing::rosCameraInfo(TestCalibration(), "image_width"));
  ::testing::internal::CaptureStderr();
  const int rc = params::runOrExit2([&] {
    loadCalibration(dir + "/bad.yaml");
    return 0;
  });
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(rc, 2);
  EXPECT_NE(err.find(dir + "/bad.yaml: key 'image_width': missing"), std::string::npos) << err;
}

TEST(CalibrationErrors, OnlyPlumbBobGoesWherePlumbBobIsAllCarried) {
  const std::string dir = testing::scratchDir("plumb_only");
  TestCalibration fisheye;
  fisheye.model = "equidistant";
  fisheye.d = {-0.013, 0.0021, -0.0041, 0.00077};
  const CameraCalibration a =
      loadCalibration(testing::writeRosCameraInfo(dir + "/f.yaml", fisheye));
  try {
    plumbBobIntrinsics(a, "the CAMERA message carries plumb-bob only");
    ADD_FAILURE() << "an equidistant calibration passed as plumb-bob";
  } catch (const params::ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), dir +
                                         "/f.yaml: distortion model 'equidistant': the CAMERA "
                                         "message carries plumb-bob only");
  }
  const CameraCalibration p =
      loadCalibration(testing::writeRosCameraInfo(dir + "/p.yaml", TestCalibration()));
  EXPECT_EQ(plumbBobIntrinsics(p, "").distortion, p.intrinsics.distortion);
}

}  // namespace
}  // namespace pcvpc::camera
