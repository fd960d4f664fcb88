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
#include <string>

#include "pcvpc/model/bearing.hpp"
#include "pcvpc/params/params.hpp"
#include "pcvpc/perception/bundle_pose.hpp"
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

TagDetection emptyDetection(std::int64_t utime, std::int64_t image_seq,
                            std::int64_t processed_utime, TagRejection why) {
  TagDetection d;  // zeros and identities: finite by construction
  d.utime = utime;
  d.processed_utime = processed_utime;
  d.image_seq = image_seq;
  d.detected = false;
  d.reason = why;
  d.tag_id = -1;
  return d;
}

namespace {

/// True when every floating-point field is finite (a detection is never published with NaN/Inf).
bool allFinite(const TagMeasurement& d) {
  for (const Vec2& c : d.corners_px) {
    if (!c.allFinite()) return false;
  }
  return d.center_px.allFinite() && d.q_cl.coeffs().allFinite() && d.bearing_c.allFinite() &&
         std::isfinite(d.distance_m) && d.p_lc_c.allFinite() && d.q_ct.coeffs().allFinite() &&
         std::isfinite(d.reprojection_error_px) && std::isfinite(d.decision_margin);
}

/// cos θ of a measured tag, θ the angle between its normal and the line of sight (from its own
/// PnP: z_T in C against the direction to its centre).
double viewCosine(const TagMeasurement& t) {
  return std::abs((t.q_ct * Vec3::UnitZ()).dot(t.bearing_c));
}

/// The weight of a measured tag's corners in the joint PnP (PerceptionParams::bundle_weighting).
double bundleWeight(const std::string& weighting, const TagMeasurement& t) {
  if (weighting == "uniform") return 1.0;
  const double edge = edgeLengthWeight(t.corners_px);
  if (weighting == "edge_length") return edge;
  const double c2 = viewCosine(t) * viewCosine(t);
  return edge * c2 * c2;  // edge_cos4
}

}  // namespace

/// Cached undistortion maps of the last intrinsics seen, and the rectified frame.
struct TagPerception::RectifyCache {
  std::array<double, 15> key{};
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

model::CameraIntrinsics intrinsicsOf(const ImageFrame& frame) {
  model::CameraIntrinsics k;
  k.width_px = frame.width_px;
  k.height_px = frame.height_px;
  k.fx_px = frame.fx_px;
  k.fy_px = frame.fy_px;
  k.cx_px = frame.cx_px;
  k.cy_px = frame.cy_px;
  const auto lens = static_cast<model::LensModel>(frame.distortion_model);
  std::array<double, 8> c = frame.distortion_ext;
  if (lens == model::LensModel::kPlumbBob) {
    c.fill(0.0);
    for (std::size_t i = 0; i < 5; ++i) c[i] = frame.distortion[i];
  }
  return model::withLens(k, lens, c);
}

TagRejection TagPerception::validateFrame(const ImageFrame& f) {
  if (f.format != PixelFormat::kMono8) return TagRejection::kBadFormat;
  if (f.width_px < kMinImageSidePx || f.height_px < kMinImageSidePx || f.stride_bytes < f.width_px)
    return TagRejection::kBadSize;
  const std::int64_t needed = static_cast<std::int64_t>(f.stride_bytes) * f.height_px;
  if (f.data == nullptr && f.size_bytes > 0) return TagRejection::kBadSize;
  if (static_cast<std::int64_t>(f.size_bytes) < needed) return TagRejection::kTruncated;
  if (static_cast<std::int64_t>(f.size_bytes) != needed) return TagRejection::kBadSize;
  const double k[4] = {f.fx_px, f.fy_px, f.cx_px, f.cy_px};
  for (double v : k) {
    if (!std::isfinite(v)) return TagRejection::kBadIntrinsics;
  }
  for (double v : f.distortion) {
    if (!std::isfinite(v)) return TagRejection::kBadIntrinsics;
  }
  for (double v : f.distortion_ext) {
    if (!std::isfinite(v)) return TagRejection::kBadIntrinsics;
  }
  if (f.distortion_model < 0 || f.distortion_model > 2) return TagRejection::kBadIntrinsics;
  if (!(f.fx_px > 0.0) || !(f.fy_px > 0.0)) return TagRejection::kBadIntrinsics;
  return TagRejection::kNone;
}

TagDetection TagPerception::finish(TagDetection det, TagRejection why) {
  det.reason = why;
  det.detected = why == TagRejection::kNone;
  if (!det.detected) det.tag_id = -1;
  ++reason_counts_[det.reason];
  return det;
}

int TagPerception::detect(const image_u8_t& im, std::vector<Candidate>* accepted, int* foreign) {
  zarray_t* dets = apriltag_detector_detect(detector_, const_cast<image_u8_t*>(&im));
  const int n = dets != nullptr ? zarray_size(dets) : 0;
  for (int i = 0; i < n; ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(dets, i, &d);
    if (std::find(params_.accepted_ids.begin(), params_.accepted_ids.end(), d->id) ==
        params_.accepted_ids.end()) {
      ++*foreign;
      continue;
    }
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

const image_u8_t* TagPerception::rectified(const ImageFrame& frame,
                                           const model::PinholeCamera& camera) {
  const model::CameraIntrinsics& k = camera.intrinsics();
  auto& rc = *rectify_;
  const std::array<double, 8>& c = camera.lensCoefficients();
  const std::array<double, 15> key{double(frame.width_px),
                                   double(frame.height_px),
                                   k.fx_px,
                                   k.fy_px,
                                   k.cx_px,
                                   k.cy_px,
                                   double(camera.lensModel()),
                                   c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]};
  if (rc.map1.empty() || key != rc.key) {
    const cv::Matx33d K(k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1);
    const cv::Size size(frame.width_px, frame.height_px);
    cv::Mat K_rect;
    if (camera.lensModel() == model::LensModel::kEquidistant) {
      // A pinhole cannot show a wide fisheye's whole field: balance 0 keeps the central part at
      // the lens's own scale, where a tag far enough off the axis to fail on the frame is.
      const cv::Vec4d D(c[0], c[1], c[2], c[3]);
      cv::fisheye::estimateNewCameraMatrixForUndistortRectify(K, D, size, cv::Matx33d::eye(),
                                                              K_rect, 0.0);
      cv::fisheye::initUndistortRectifyMap(K, D, cv::Matx33d::eye(), K_rect, size, CV_16SC2,
                                           rc.map1, rc.map2);
    } else {
      // Undistorted pinhole camera of the same size that still sees every pixel of the frame
      // (alpha = 1; for barrel distortion its focal length is a little shorter).
      const cv::Mat D = camera.lensModel() == model::LensModel::kPlumbBob
                            ? cv::Mat(cv::Matx<double, 1, 5>(c.data()))
                            : cv::Mat(cv::Matx<double, 1, 8>(c.data()));
      K_rect = cv::getOptimalNewCameraMatrix(K, D, size, 1.0, size);
      cv::initUndistortRectifyMap(K, D, cv::noArray(), K_rect, size, CV_16SC2, rc.map1, rc.map2);
    }
    rc.k_rect = {K_rect.at<double>(0, 0), K_rect.at<double>(1, 1), K_rect.at<double>(0, 2),
                 K_rect.at<double>(1, 2)};
    rc.key = key;
  }
  const cv::Mat src(frame.height_px, frame.width_px, CV_8U, const_cast<std::uint8_t*>(frame.data),
                    static_cast<std::size_t>(frame.stride_bytes));
  cv::remap(src, rc.image, rc.map1, rc.map2, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  rc.view = std::make_unique<image_u8_t>(
      image_u8_t{rc.image.cols, rc.image.rows, static_cast<int32_t>(rc.image.step), rc.image.data});
  return rc.view.get();
}

TagDetection TagPerception::process(const ImageFrame& frame, std::int64_t processed_utime) {
  TagDetection msg = emptyDetection(frame.utime, frame.seq, processed_utime, TagRejection::kNone);
  const TagRejection invalid = validateFrame(frame);
  if (invalid != TagRejection::kNone) {
    ++counters_.dropped_invalid;
    msg.reason = invalid;
    ++reason_counts_[invalid];
    return msg;
  }
  ++counters_.received;

  const model::PinholeCamera camera(intrinsicsOf(frame));
  const bool distorted = camera.hasDistortion();
  const int target = params_.targetId();
  // The ids whose measurement is the frame's feature: the target, or every tag of the bundle.
  const auto isFeature = [this, target](int id) {
    if (!params_.bundleOn()) return id == target;
    return std::find(params_.bundle_ids.begin(), params_.bundle_ids.end(), id) !=
           params_.bundle_ids.end();
  };
  const auto hasTarget = [&isFeature](const std::vector<Candidate>& cs) {
    return std::any_of(cs.begin(), cs.end(),
                       [&isFeature](const Candidate& c) { return isFeature(c.id); });
  };

  // Detect on the frame itself (the detector only reads the buffer it wraps).
  const image_u8_t im{frame.width_px, frame.height_px, frame.stride_bytes,
                      const_cast<std::uint8_t*>(frame.data)};
  std::vector<Candidate> accepted;
  int foreign = 0;
  int n = detect(im, &accepted, &foreign);
  if (!hasTarget(accepted) && distorted && params_.rectify_fallback) {
    // Strong distortion bends the border so much that AprilTag's straight-line quads (and the bit
    // sampling through them) fail: try once more on the undistorted image and map the corners
    // back into the frame, where they are refined like any other.
    std::vector<Candidate> again;
    int foreign2 = 0;
    const int n2 = detect(*rectified(frame, camera), &again, &foreign2);
    n = std::max(n, n2);
    foreign = std::max(foreign, foreign2);
    const std::array<double, 4>& kr = rectify_->k_rect;
    for (Candidate& c : again) {
      for (Vec2& p : c.corners)
        p = camera.normalisedToPixel(Vec2((p.x() - kr[2]) / kr[0], (p.y() - kr[3]) / kr[1]));
    }
    // Tags the frame itself yielded keep their corners from it.
    for (const Candidate& c : again) {
      if (std::none_of(accepted.begin(), accepted.end(),
                       [&c](const Candidate& a) { return a.id == c.id; }))
        accepted.push_back(c);
    }
  }
  wrong_id_tags_ += foreign;
  if (n == 0) return finish(msg, TagRejection::kNoTag);
  if (accepted.empty()) return finish(msg, TagRejection::kWrongId);
  // Best first: fewest corrected bits, then highest decision margin.
  std::stable_sort(accepted.begin(), accepted.end(), [](const Candidate& a, const Candidate& b) {
    return a.hamming != b.hamming ? a.hamming < b.hamming : a.margin > b.margin;
  });

  const bool refine =
      params_.refine_corners == "always" || (params_.refine_corners == "distorted" && distorted);
  const GrayView view{frame.data, frame.width_px, frame.height_px, frame.stride_bytes};

  // Every candidate is checked; per id, the best one that passes is measured. For the target (with
  // a bundle: any bundle tag), the first (best) candidate decides the reason and the diagnostics,
  // later ones only replace them when they pass.
  TagRejection why = TagRejection::kOtherTag;  // until a candidate with the target's id is seen
  bool target_seen = false;
  for (Candidate& c : accepted) {
    const bool measured = std::any_of(msg.tags.begin(), msg.tags.end(),
                                      [&c](const TagMeasurement& t) { return t.tag_id == c.id; });
    if (measured || msg.tags.size() >= TagDetection::kMaxTagsPerFrame) continue;
    TagRejection cand_why = TagRejection::kNone;
    TagPose pose;
    c.center = projectiveCentrePx(c.corners, camera);
    if (c.hamming > params_.max_hamming) {
      cand_why = TagRejection::kHamming;
    } else if (c.margin < params_.min_decision_margin) {
      cand_why = TagRejection::kLowMargin;
    } else {
      if (refine) {
        const CornerRefinementResult r =
            refineCornersUndistorted(view, camera, c.corners, family_->width_at_border);
        if (r.ok) {
          c.corners = r.corners_px;
          c.center = projectiveCentrePx(c.corners, camera);
        }
      }
      pose = solveTagPose(c.corners, camera, params_.tagSizeOf(c.id), pose_method_,
                          params_.pose_refine_lm);
      if (!pose.ok)
        cand_why = TagRejection::kPnpFailed;
      else if (pose.reprojection_error_px > params_.max_reprojection_error_px)
        cand_why = TagRejection::kReprojection;
    }
    TagMeasurement m;
    if (cand_why == TagRejection::kNone) {
      // The feature (paper §II-B): bearing and distance of the tag centre from the PnP
      // translation.
      const Vec3& t = pose.p_c;
      m.tag_id = c.id;
      m.corners_px = c.corners;
      m.center_px = c.center;
      m.distance_m = t.norm();
      m.p_lc_c = t;
      m.bearing_c = t / m.distance_m;
      m.q_cl = model::bearingQuatFromVector(t);  // θ(t/|t|, e_z) as a rotation
      m.q_ct = pose.q_ct;
      m.reprojection_error_px = pose.reprojection_error_px;
      m.decision_margin = c.margin;
      m.hamming = c.hamming;
      // Never publish NaN/Inf (a consumer's decodeChecked would drop the whole message).
      if (!allFinite(m)) cand_why = TagRejection::kPnpFailed;
    }
    if (isFeature(c.id) && (!target_seen || cand_why == TagRejection::kNone)) {
      why = cand_why;
      msg.corners_px = c.corners;
      msg.center_px = c.center;
      msg.decision_margin = c.margin;
      msg.hamming = c.hamming;
      msg.reprojection_error_px = pose.ok ? pose.reprojection_error_px : 0.0;
      if (!std::isfinite(msg.reprojection_error_px)) msg.reprojection_error_px = 0.0;
      if (!msg.center_px.allFinite()) msg.center_px = Vec2::Zero();
      for (Vec2& p : msg.corners_px) {
        if (!p.allFinite()) p = Vec2::Zero();
      }
      if (cand_why == TagRejection::kNone) {
        msg.tag_id = m.tag_id;
        msg.distance_m = m.distance_m;
        msg.p_lc_c = m.p_lc_c;
        msg.bearing_c = m.bearing_c;
        msg.q_cl = m.q_cl;
        msg.q_ct = m.q_ct;
      }
      target_seen = true;
    }
    if (cand_why == TagRejection::kNone) msg.tags.push_back(m);
  }
  std::sort(msg.tags.begin(), msg.tags.end(),
            [](const TagMeasurement& a, const TagMeasurement& b) { return a.tag_id < b.tag_id; });
  if (params_.bundleOn() && why == TagRejection::kNone) {
    why = measureLandmark(camera, &msg);
    if (why != TagRejection::kNone) {
      // Not detected: no pose at the top level (a bundle tag's own may have been copied there).
      const TagMeasurement none;
      msg.distance_m = none.distance_m;
      msg.p_lc_c = none.p_lc_c;
      msg.bearing_c = none.bearing_c;
      msg.q_cl = none.q_cl;
      msg.q_ct = none.q_ct;
    }
  }
  return finish(msg, why);
}

TagRejection TagPerception::measureLandmark(const model::PinholeCamera& camera,
                                            TagDetection* msg) const {
  // Every measured bundle tag, with its own PnP as a starting point for the joint one.
  std::vector<BundleObservation> obs;
  std::vector<std::size_t> index;  // obs[k] is msg->tags[index[k]]
  for (const BundleTag& b : params_.bundleTags()) {
    for (std::size_t i = 0; i < msg->tags.size(); ++i) {
      const TagMeasurement& t = msg->tags[i];
      if (t.tag_id != b.id) continue;
      BundleObservation o;
      o.tag = b;
      o.corners_px = t.corners_px;
      o.weight = bundleWeight(params_.bundle_weighting, t);
      o.p_c = t.p_lc_c;
      o.q_ct = t.q_ct;
      if (!(o.weight > 0.0)) o.weight = 1.0;  // a degenerate quad never passes the PnP anyway
      obs.push_back(o);
      index.push_back(i);
    }
  }
  if (obs.empty()) return TagRejection::kPnpFailed;
  // Tags seen more obliquely than the limit have corners several times worse (perception README,
  // `pcvpc_bench bundle_pnp`): left out while a tag within the limit is measured.
  const double cos_limit = std::cos(params_.bundle_max_obliquity_deg * M_PI / 180.0);
  const auto oblique = [&](std::size_t k) {
    return viewCosine(msg->tags[index[k]]) < cos_limit - 1e-12;
  };
  std::size_t within = 0;
  for (std::size_t k = 0; k < obs.size(); ++k) within += oblique(k) ? 0 : 1;
  if (within > 0 && within < obs.size()) {
    for (std::size_t k = obs.size(); k-- > 0;) {
      if (!oblique(k)) continue;
      obs.erase(obs.begin() + static_cast<std::ptrdiff_t>(k));
      index.erase(index.begin() + static_cast<std::ptrdiff_t>(k));
    }
  }
  // A tag that the joint pose does not explain (each passed its own checks, so it is a wrong
  // pose in L or a misdetection) is left out and the rest solved again.
  BundlePose pose = solveBundlePose(obs, camera);
  while (pose.ok && obs.size() > 1) {
    const auto worst = std::max_element(pose.tag_errors_px.begin(), pose.tag_errors_px.end());
    if (!(*worst > params_.max_reprojection_error_px)) break;
    const auto k = static_cast<std::size_t>(worst - pose.tag_errors_px.begin());
    obs.erase(obs.begin() + static_cast<std::ptrdiff_t>(k));
    index.erase(index.begin() + static_cast<std::ptrdiff_t>(k));
    pose = solveBundlePose(obs, camera);
  }
  if (!pose.ok) return TagRejection::kPnpFailed;
  if (pose.reprojection_error_px > params_.max_reprojection_error_px)
    return TagRejection::kReprojection;
  // The top level: the landmark's feature (paper §II-B) at L's origin, and L's orientation.
  std::size_t heaviest = 0;
  int hamming = 0;
  for (std::size_t k = 0; k < obs.size(); ++k) {
    if (obs[k].weight > obs[heaviest].weight) heaviest = k;
    hamming = std::max(hamming, msg->tags[index[k]].hamming);
    msg->tags[index[k]].in_landmark = true;
  }
  const TagMeasurement& h = msg->tags[index[heaviest]];
  TagMeasurement m;
  m.tag_id = params_.targetId();
  m.corners_px = h.corners_px;
  Vec2 centre = Vec2::Zero();
  m.center_px = camera.project(pose.p_c, &centre) ? centre : Vec2::Zero();
  m.distance_m = pose.p_c.norm();
  m.p_lc_c = pose.p_c;
  m.bearing_c = pose.p_c / m.distance_m;
  m.q_cl = model::bearingQuatFromVector(pose.p_c);
  m.q_ct = pose.q_cl;
  m.reprojection_error_px = pose.reprojection_error_px;
  m.decision_margin = h.decision_margin;
  m.hamming = hamming;
  if (!allFinite(m)) {
    for (TagMeasurement& t : msg->tags) t.in_landmark = false;
    return TagRejection::kPnpFailed;
  }
  static_cast<TagMeasurement&>(*msg) = m;
  msg->landmark_tags = static_cast<int>(obs.size());
  return TagRejection::kNone;
}

}  // namespace pcvpc::perception
