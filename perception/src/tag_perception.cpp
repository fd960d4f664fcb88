#include "pcvpc/perception/tag_perception.hpp"

#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h10.h>
#include <apriltag/tag36h11.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "pcvpc/model/bearing.hpp"
#include "pcvpc/params/params.hpp"
#include "pcvpc/perception/corner_refinement.hpp"

namespace pcvpc::perception {

using model::Quat;
using model::Vec2;
using model::Vec3;

namespace {

// AprilTag 3 places the centre of pixel (i, j) at (i + 0.5, j + 0.5) (its line fits add
// "delta = 0.5 for pixel centre bias"); this project uses OpenCV's convention, centre at (i, j).
constexpr double kAprilTagPixelOffset = 0.5;

// Smallest frame handed to the detector: its decimation and border handling assume a few pixels.
constexpr int kMinImageSidePx = 8;

struct FamilyEntry {
  const char* name;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};
constexpr FamilyEntry kFamilies[] = {
    {"tag36h11", &tag36h11_create, &tag36h11_destroy},
    {"tag36h10", &tag36h10_create, &tag36h10_destroy},
    {"tag25h9", &tag25h9_create, &tag25h9_destroy},
    {"tag16h5", &tag16h5_create, &tag16h5_destroy},
};

void setIdentity(double* q) {
  q[0] = 1.0;
  q[1] = q[2] = q[3] = 0.0;
}

/// Image of the tag centre: the diagonals' intersection in undistorted coordinates (a projective
/// invariant of the square), mapped back into the distorted image.
Vec2 projectiveCentrePx(const std::array<Vec2, 4>& corners_px, const model::PinholeCamera& cam) {
  std::array<Vec3, 4> h;
  for (int i = 0; i < 4; ++i) {
    const Vec2 xy = cam.pixelToNormalised(corners_px[i]);
    h[i] = Vec3(xy.x(), xy.y(), 1.0);
  }
  const Vec3 c = h[0].cross(h[2]).cross(h[1].cross(h[3]));
  if (!(std::abs(c.z()) > 1e-12))
    return 0.25 * (corners_px[0] + corners_px[1] + corners_px[2] + corners_px[3]);
  return cam.normalisedToPixel(Vec2(c.x() / c.z(), c.y() / c.z()));
}

}  // namespace

tag_detection_t emptyDetection(std::int64_t utime, std::int64_t image_seq,
                               std::int64_t processed_utime, const std::string& why) {
  tag_detection_t m{};
  m.utime = utime;
  m.processed_utime = processed_utime;
  m.image_seq = image_seq;
  m.detected = false;
  m.reason = why;
  m.tag_id = -1;
  for (auto& c : m.corners_px) c[0] = c[1] = 0.0;
  m.center_px[0] = m.center_px[1] = 0.0;
  setIdentity(m.q_cl);
  m.bearing[0] = m.bearing[1] = 0.0;
  m.bearing[2] = 1.0;
  m.distance = 0.0;
  m.p_c[0] = m.p_c[1] = m.p_c[2] = 0.0;
  setIdentity(m.q_ct);
  m.reprojection_error_px = 0.0;
  m.decision_margin = 0.0;
  m.hamming = 0;
  return m;
}

/// Cached undistortion maps of the last intrinsics seen, and the rectified frame.
struct TagPerception::RectifyCache {
  std::array<double, 11> key{};
  std::array<double, 4> k_rect{};  // fx, fy, cx, cy of the rectified camera [px]
  cv::Mat map1, map2, image;
  std::unique_ptr<image_u8_t> view;
};

TagPerception::TagPerception(const PerceptionParams& params)
    : params_(pcvpc::params::validated(params)),  // experiments build params in code
      pose_method_(poseMethodFromString(params.pose_method)),
      rectify_(std::make_unique<RectifyCache>()) {
  for (const FamilyEntry& f : kFamilies) {
    if (params_.family == f.name) {
      family_ = f.create();
      family_destroy_ = f.destroy;
    }
  }
  if (family_ == nullptr)
    throw std::invalid_argument("unknown AprilTag family '" + params_.family + "'");
  if (params_.max_hamming < 0 || params_.max_hamming > 2) {
    family_destroy_(family_);
    throw std::invalid_argument("max_hamming must be 0..2");
  }
  detector_ = apriltag_detector_create();
  apriltag_detector_add_family_bits(detector_, family_, params_.max_hamming);
  detector_->quad_decimate = static_cast<float>(params_.quad_decimate);
  detector_->quad_sigma = static_cast<float>(params_.quad_sigma);
  detector_->nthreads = params_.nthreads;
  detector_->refine_edges = params_.refine_edges;
  detector_->decode_sharpening = params_.decode_sharpening;
  detector_->debug = false;
  detector_->qtp.min_cluster_pixels = params_.quad_min_cluster_pixels;
  detector_->qtp.min_white_black_diff = params_.quad_min_white_black_diff;
  detector_->qtp.max_line_fit_mse = static_cast<float>(params_.quad_max_line_fit_mse);
}

TagPerception::~TagPerception() {
  if (detector_ != nullptr) apriltag_detector_destroy(detector_);
  if (family_ != nullptr) family_destroy_(family_);
}

std::string TagPerception::validateFrame(const image_t& f) {
  if (f.format != "mono8") return reason::kBadFormat;
  if (f.width < kMinImageSidePx || f.height < kMinImageSidePx || f.stride < f.width)
    return reason::kBadSize;
  const std::int64_t needed = static_cast<std::int64_t>(f.stride) * f.height;
  if (f.size < 0 || static_cast<std::size_t>(f.size) != f.data.size()) return reason::kBadSize;
  if (static_cast<std::int64_t>(f.data.size()) < needed) return reason::kTruncated;
  if (static_cast<std::int64_t>(f.data.size()) != needed) return reason::kBadSize;
  const double k[4] = {f.fx, f.fy, f.cx, f.cy};
  for (double v : k) {
    if (!std::isfinite(v)) return reason::kBadIntrinsics;
  }
  for (double v : f.distortion) {
    if (!std::isfinite(v)) return reason::kBadIntrinsics;
  }
  if (!(f.fx > 0.0) || !(f.fy > 0.0)) return reason::kBadIntrinsics;
  return "";
}

tag_detection_t TagPerception::finish(tag_detection_t msg, const char* why) {
  msg.reason = why;
  msg.detected = msg.reason.empty();
  if (!msg.detected) msg.tag_id = -1;
  ++reason_counts_[msg.reason];
  return msg;
}

int TagPerception::detect(const image_u8_t& im, std::vector<Candidate>* accepted) {
  zarray_t* dets = apriltag_detector_detect(detector_, const_cast<image_u8_t*>(&im));
  const int n = dets != nullptr ? zarray_size(dets) : 0;
  for (int i = 0; i < n; ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(dets, i, &d);
    if (std::find(params_.accepted_ids.begin(), params_.accepted_ids.end(), d->id) ==
        params_.accepted_ids.end())
      continue;
    Candidate c;
    c.id = d->id;
    c.hamming = d->hamming;
    c.margin = d->decision_margin;
    for (int j = 0; j < 4; ++j)
      c.corners[j] = Vec2(d->p[j][0] - kAprilTagPixelOffset, d->p[j][1] - kAprilTagPixelOffset);
    accepted->push_back(c);
  }
  if (dets != nullptr) apriltag_detections_destroy(dets);
  return n;
}

const image_u8_t* TagPerception::rectified(const image_t& frame,
                                           const model::PinholeCamera& camera) {
  const model::CameraIntrinsics& k = camera.intrinsics();
  auto& rc = *rectify_;
  const std::array<double, 11> key{double(frame.width),
                                   double(frame.height),
                                   k.fx_px,
                                   k.fy_px,
                                   k.cx_px,
                                   k.cy_px,
                                   k.distortion[0],
                                   k.distortion[1],
                                   k.distortion[2],
                                   k.distortion[3],
                                   k.distortion[4]};
  if (rc.map1.empty() || key != rc.key) {
    // Undistorted pinhole camera of the same size that still sees every pixel of the frame
    // (alpha = 1; for barrel distortion its focal length is a little shorter).
    const cv::Matx33d K(k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1);
    const cv::Vec<double, 5> D(k.distortion[0], k.distortion[1], k.distortion[2], k.distortion[3],
                               k.distortion[4]);
    const cv::Size size(frame.width, frame.height);
    const cv::Mat K_rect = cv::getOptimalNewCameraMatrix(K, D, size, 1.0, size);
    rc.k_rect = {K_rect.at<double>(0, 0), K_rect.at<double>(1, 1), K_rect.at<double>(0, 2),
                 K_rect.at<double>(1, 2)};
    cv::initUndistortRectifyMap(K, D, cv::noArray(), K_rect, size, CV_16SC2, rc.map1, rc.map2);
    rc.key = key;
  }
  const cv::Mat src(frame.height, frame.width, CV_8U, const_cast<std::uint8_t*>(frame.data.data()),
                    static_cast<std::size_t>(frame.stride));
  cv::remap(src, rc.image, rc.map1, rc.map2, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  rc.view = std::make_unique<image_u8_t>(
      image_u8_t{rc.image.cols, rc.image.rows, static_cast<int32_t>(rc.image.step), rc.image.data});
  return rc.view.get();
}

tag_detection_t TagPerception::process(const image_t& frame, std::int64_t processed_utime) {
  tag_detection_t msg = emptyDetection(frame.utime, frame.seq, processed_utime, "");
  const std::string invalid = validateFrame(frame);
  if (!invalid.empty()) {
    ++counters_.dropped_invalid;
    msg.reason = invalid;
    ++reason_counts_[invalid];
    return msg;
  }
  ++counters_.received;

  model::CameraIntrinsics k;
  k.width_px = frame.width;
  k.height_px = frame.height;
  k.fx_px = frame.fx;
  k.fy_px = frame.fy;
  k.cx_px = frame.cx;
  k.cy_px = frame.cy;
  for (int i = 0; i < 5; ++i) k.distortion[i] = frame.distortion[i];
  const model::PinholeCamera camera(k);
  const bool distorted = camera.hasDistortion();

  // Detect on the frame itself (the detector only reads the buffer it wraps).
  const image_u8_t im{frame.width, frame.height, frame.stride,
                      const_cast<std::uint8_t*>(frame.data.data())};
  std::vector<Candidate> accepted;
  int n = detect(im, &accepted);
  if (accepted.empty() && distorted && params_.rectify_fallback) {
    // Strong distortion bends the border so much that AprilTag's straight-line quads (and the bit
    // sampling through them) fail: try once more on the undistorted image and map the corners
    // back into the frame, where they are refined like any other.
    const int n2 = detect(*rectified(frame, camera), &accepted);
    n = std::max(n, n2);
    const std::array<double, 4>& kr = rectify_->k_rect;
    for (Candidate& c : accepted) {
      for (Vec2& p : c.corners)
        p = camera.normalisedToPixel(Vec2((p.x() - kr[2]) / kr[0], (p.y() - kr[3]) / kr[1]));
    }
  }
  if (n == 0) return finish(msg, reason::kNoTag);
  if (accepted.empty()) return finish(msg, reason::kWrongId);
  // Best first: fewest corrected bits, then highest decision margin.
  std::stable_sort(accepted.begin(), accepted.end(), [](const Candidate& a, const Candidate& b) {
    return a.hamming != b.hamming ? a.hamming < b.hamming : a.margin > b.margin;
  });

  const bool refine =
      params_.refine_corners == "always" || (params_.refine_corners == "distorted" && distorted);
  const GrayView view{frame.data.data(), frame.width, frame.height, frame.stride};

  // The first candidate decides the reason; later ones only get a chance if it fails.
  const char* why = reason::kNoTag;
  for (std::size_t ci = 0; ci < accepted.size(); ++ci) {
    Candidate& c = accepted[ci];
    const char* cand_why = "";
    TagPose pose;
    c.center = projectiveCentrePx(c.corners, camera);
    if (c.hamming > params_.max_hamming) {
      cand_why = reason::kHamming;
    } else if (c.margin < params_.min_decision_margin) {
      cand_why = reason::kLowMargin;
    } else {
      if (refine) {
        const CornerRefinementResult r =
            refineCornersUndistorted(view, camera, c.corners, family_->width_at_border);
        if (r.ok) {
          c.corners = r.corners_px;
          c.center = projectiveCentrePx(c.corners, camera);
        }
      }
      pose =
          solveTagPose(c.corners, camera, params_.tag_size_m, pose_method_, params_.pose_refine_lm);
      if (!pose.ok)
        cand_why = reason::kPnpFailed;
      else if (pose.reprojection_error_px > params_.max_reprojection_error_px)
        cand_why = reason::kReprojection;
    }
    if (ci == 0 || cand_why[0] == '\0') {
      why = cand_why;
      for (int j = 0; j < 4; ++j) {
        msg.corners_px[j][0] = c.corners[j].x();
        msg.corners_px[j][1] = c.corners[j].y();
      }
      msg.center_px[0] = c.center.x();
      msg.center_px[1] = c.center.y();
      msg.decision_margin = c.margin;
      msg.hamming = c.hamming;
      msg.reprojection_error_px = pose.ok ? pose.reprojection_error_px : 0.0;
    }
    if (cand_why[0] != '\0') continue;

    // The feature (paper §II-B): bearing and distance of the tag centre from the PnP translation.
    const Vec3& t = pose.p_c;
    const double d = t.norm();
    const Vec3 n_c = t / d;
    const Quat q_cl = model::bearingQuatFromVector(t);  // θ(t/|t|, e_z) as a rotation
    msg.tag_id = c.id;
    msg.distance = d;
    for (int j = 0; j < 3; ++j) {
      msg.p_c[j] = t[j];
      msg.bearing[j] = n_c[j];
    }
    model::toWxyz(q_cl, msg.q_cl);
    model::toWxyz(pose.q_ct, msg.q_ct);
    break;
  }
  if (!transport::allFinite(msg)) {
    // Never publish NaN/Inf (a consumer's decodeChecked would drop the message).
    return finish(emptyDetection(frame.utime, frame.seq, processed_utime, ""), reason::kPnpFailed);
  }
  return finish(msg, why);
}

}  // namespace pcvpc::perception
