#include "pcvpc/perception/bundle_pose.hpp"

#include <cmath>
#include <limits>

#include "pcvpc/perception/tag_pose.hpp"

namespace pcvpc::perception {

using model::Quat;
using model::Vec2;
using model::Vec3;

namespace {

using Mat3 = Eigen::Matrix3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

Mat3 skew(const Vec3& v) {
  Mat3 s;
  s << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return s;
}

/// Corners in L and their undistorted normalised image points, with the weight of their tag.
struct Point {
  Vec3 X_l;
  Vec2 xy;
  double w;
};

/// E(R, t) (file comment); +inf when a point is not in front of the camera.
double cost(const std::vector<Point>& pts, const Mat3& R, const Vec3& t) {
  double e = 0.0;
  for (const Point& p : pts) {
    const Vec3 P = R * p.X_l + t;
    if (!(P.z() > 1e-9)) return std::numeric_limits<double>::infinity();
    e += p.w * (P.head<2>() / P.z() - p.xy).squaredNorm();
  }
  return e;
}

}  // namespace

std::array<Vec3, 4> bundleCornersInL(const BundleTag& tag) {
  std::array<Vec3, 4> c = tagObjectPoints(tag.size_m);
  for (Vec3& p : c) p = tag.p_l + tag.q_lt * p;
  return c;
}

void landmarkPoseFromTag(const BundleTag& tag, const Vec3& p_ct_c, const Quat& q_ct, Vec3* p_cl_c,
                         Quat* q_cl) {
  *q_cl = (q_ct * tag.q_lt.conjugate()).normalized();
  *p_cl_c = p_ct_c - *q_cl * tag.p_l;
}

double edgeLengthWeight(const std::array<Vec2, 4>& c) {
  double sum = 0.0;
  for (int i = 0; i < 4; ++i) sum += (c[(i + 1) % 4] - c[i]).norm();
  return 0.25 * sum;
}

BundlePose solveBundlePose(const std::vector<BundleObservation>& obs,
                           const model::PinholeCamera& camera, int max_iterations) {
  BundlePose out;
  if (obs.empty()) return out;
  std::vector<Point> pts;
  pts.reserve(4 * obs.size());
  for (const BundleObservation& o : obs) {
    if (!(o.weight > 0.0) || !std::isfinite(o.weight)) return out;
    const std::array<Vec3, 4> X = bundleCornersInL(o.tag);
    for (int j = 0; j < 4; ++j) {
      const Vec2 xy = camera.pixelToNormalised(o.corners_px[j]);
      if (!xy.allFinite()) return out;
      pts.push_back({X[j], xy, o.weight});
    }
  }
  // Start: the single-tag landmark pose that explains all corners best.
  Mat3 R = Mat3::Identity();
  Vec3 t = Vec3::Zero();
  double e = std::numeric_limits<double>::infinity();
  for (const BundleObservation& o : obs) {
    Vec3 t0;
    Quat q0;
    landmarkPoseFromTag(o.tag, o.p_c, o.q_ct, &t0, &q0);
    if (!t0.allFinite() || !q0.coeffs().allFinite()) continue;
    const Mat3 R0 = q0.toRotationMatrix();
    const double e0 = cost(pts, R0, t0);
    if (e0 < e) {
      e = e0;
      R = R0;
      t = t0;
    }
  }
  if (!std::isfinite(e)) return out;
  // Levenberg–Marquardt (Marquardt's diagonal scaling) on the right-perturbation (δθ, δt).
  double lambda = 1e-3;
  for (int it = 0; it < max_iterations; ++it) {
    Mat6 H = Mat6::Zero();
    Vec6 g = Vec6::Zero();
    for (const Point& p : pts) {
      const Vec3 P = R * p.X_l + t;
      const double iz = 1.0 / P.z();
      Eigen::Matrix<double, 2, 3> dpi;
      dpi << iz, 0.0, -P.x() * iz * iz, 0.0, iz, -P.y() * iz * iz;
      Eigen::Matrix<double, 2, 6> J;
      J.leftCols<3>() = -dpi * R * skew(p.X_l);
      J.rightCols<3>() = dpi;
      const Vec2 r = P.head<2>() * iz - p.xy;
      H += p.w * J.transpose() * J;
      g += p.w * J.transpose() * r;
    }
    bool improved = false;
    Vec6 d = Vec6::Zero();
    for (int tries = 0; tries < 10 && !improved; ++tries) {
      Mat6 A = H;
      A.diagonal() *= 1.0 + lambda;
      d = A.ldlt().solve(-g);
      if (!d.allFinite()) break;
      const Vec3 dth = d.head<3>();
      const double ang = dth.norm();
      const Mat3 dR =
          ang > 0.0 ? Eigen::AngleAxisd(ang, dth / ang).toRotationMatrix() : Mat3::Identity();
      const Mat3 R1 = R * dR;
      const Vec3 t1 = t + d.tail<3>();
      const double e1 = cost(pts, R1, t1);
      if (e1 <= e) {
        R = R1;
        t = t1;
        improved = e1 < e;
        const double de = e - e1;
        e = e1;
        lambda = std::max(lambda * 0.1, 1e-9);
        ++out.iterations;
        if (de <= 1e-14 * (1.0 + e)) improved = false;
        break;
      }
      lambda *= 10.0;
    }
    if (!improved || d.norm() < 1e-12) break;
  }
  Eigen::JacobiSVD<Mat3> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  R = svd.matrixU() * svd.matrixV().transpose();  // back onto SO(3) after the updates
  if (!R.allFinite() || !t.allFinite() || !(t.z() > 0.0)) return out;
  out.q_cl = Quat(R).normalized();
  out.p_c = t;
  double sum = 0.0;
  int n = 0;
  out.tag_errors_px.reserve(obs.size());
  for (const BundleObservation& o : obs) {
    const std::array<Vec3, 4> X = bundleCornersInL(o.tag);
    double s = 0.0;
    for (int j = 0; j < 4; ++j) {
      Vec2 px;
      if (!camera.project(R * X[j] + t, &px)) {
        s = std::numeric_limits<double>::infinity();
        break;
      }
      s += (px - o.corners_px[j]).squaredNorm();
    }
    out.tag_errors_px.push_back(std::sqrt(s / 4.0));
    sum += s;
    n += 4;
  }
  out.reprojection_error_px = std::sqrt(sum / n);
  out.ok = std::isfinite(out.reprojection_error_px);
  return out;
}

}  // namespace pcvpc::perception
