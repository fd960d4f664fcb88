#include "pcvpc/perception/corner_refinement.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <vector>

namespace pcvpc::perception {

using model::Vec2;
using model::Vec3;

namespace {

/// Bilinear sample; false outside the image (pixel centres at integers).
bool sample(const GrayView& im, double u, double v, double* out) {
  if (!(u >= 0.0 && v >= 0.0 && u <= im.width - 1.0 && v <= im.height - 1.0)) return false;
  const int x0 = std::min(static_cast<int>(u), im.width - 2);
  const int y0 = std::min(static_cast<int>(v), im.height - 2);
  const double fx = u - x0, fy = v - y0;
  const std::uint8_t* r0 = im.data + static_cast<std::ptrdiff_t>(y0) * im.stride + x0;
  const std::uint8_t* r1 = r0 + im.stride;
  *out = (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
  return true;
}

/// Line a·x = c (|a| = 1) through 2-D points by total least squares.
struct Line {
  Vec2 a;
  double c = 0.0;
};

bool fitLine(const std::vector<Vec2>& pts, Line* line) {
  if (pts.size() < 3) return false;
  Vec2 mean = Vec2::Zero();
  for (const Vec2& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
  for (const Vec2& p : pts) C += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(C);
  line->a = es.eigenvectors().col(0);  // smallest eigenvalue: the normal
  line->c = line->a.dot(mean);
  return line->a.allFinite();
}

bool intersect(const Line& l1, const Line& l2, Vec2* p) {
  Eigen::Matrix2d A;
  A.row(0) = l1.a.transpose();
  A.row(1) = l2.a.transpose();
  const double det = A.determinant();
  if (std::abs(det) < 1e-9) return false;
  *p = A.inverse() * Vec2(l1.c, l2.c);
  return p->allFinite();
}

}  // namespace

CornerRefinementResult refineCornersUndistorted(const GrayView& im,
                                                const model::PinholeCamera& camera,
                                                const std::array<Vec2, 4>& corners_in,
                                                int cells_across_border, int iterations) {
  CornerRefinementResult res;
  if (im.data == nullptr || im.width < 2 || im.height < 2) return res;
  std::array<Vec2, 4> px = corners_in;
  std::array<Vec2, 4> xy;
  for (int i = 0; i < 4; ++i) xy[i] = camera.pixelToNormalised(px[i]);
  Vec2 centre_px = Vec2::Zero();
  for (const Vec2& p : px) centre_px += 0.25 * p;

  double edge_rms = 0.0;
  for (int it = 0; it < iterations; ++it) {
    std::array<Line, 4> lines;
    double sq_sum = 0.0;
    int sq_n = 0;
    for (int e = 0; e < 4; ++e) {
      const Vec2 a_xy = xy[e], b_xy = xy[(e + 1) % 4];
      const double edge_px = (px[(e + 1) % 4] - px[e]).norm();
      // Search half-width: inside the black border cell and inside the white border cell.
      const double cell_px = edge_px / std::max(1, cells_across_border);
      // Going outward, the nearest other dark-to-bright steps are two cells inside (between
      // payload bits) and one cell outside (white border -> a brighter background), so a search
      // of ±0.8 cell finds only this edge, also when the current corners are off by half a cell.
      const double range = std::clamp(0.8 * cell_px, 1.0, 8.0);  // <= 32 steps of 0.25 px
      const int n_samples = std::clamp(static_cast<int>(edge_px / 2.0), 6, 40);
      std::vector<Vec2> edge_xy;
      for (int k = 0; k < n_samples; ++k) {
        // Skip the ends, where the neighbouring edge's step interferes.
        const double f = 0.1 + 0.8 * (k + 0.5) / n_samples;
        const Vec2 q_xy = a_xy + f * (b_xy - a_xy);
        const Vec2 q = camera.normalisedToPixel(q_xy);
        // Local edge direction in the image (distortion bends it): finite difference.
        const Vec2 q2 = camera.normalisedToPixel(q_xy + 1e-3 * (b_xy - a_xy));
        Vec2 dir = q2 - q;
        if (!(dir.norm() > 0.0)) continue;
        dir.normalize();
        Vec2 nrm(-dir.y(), dir.x());
        if (nrm.dot(q - centre_px) < 0.0) nrm = -nrm;  // outward: dark border -> bright border
        // Intensity profile along the normal; the edge is the centroid of the dark-to-bright
        // gradient in a 1.5 px window around its maximum (robust to noise elsewhere).
        const double step = 0.25;
        const int m = static_cast<int>(std::ceil(range / step));
        double profile[2 * 32 + 1];
        bool okp = true;
        for (int j = -m; j <= m; ++j) {
          if (!sample(im, q.x() + j * step * nrm.x(), q.y() + j * step * nrm.y(),
                      &profile[j + m])) {
            okp = false;
            break;
          }
        }
        if (!okp) continue;
        int jmax = 0;
        double gmax = 0.0;
        for (int j = 0; j < 2 * m; ++j) {
          const double g = profile[j + 1] - profile[j];
          if (g > gmax) {
            gmax = g;
            jmax = j;
          }
        }
        // Centroid of the whole positive gradient lobe around the maximum (its width follows
        // the blur), stopping where the gradient falls below 5 % of the peak.
        const double g_floor = 0.05 * gmax;
        int jlo = jmax, jhi = jmax;
        while (jlo > 0 && profile[jlo] - profile[jlo - 1] > g_floor) --jlo;
        while (jhi < 2 * m - 1 && profile[jhi + 2] - profile[jhi + 1] > g_floor) ++jhi;
        double wsum = 0.0, xsum = 0.0;
        for (int j = jlo; j <= jhi; ++j) {
          const double g = profile[j + 1] - profile[j];
          wsum += g;
          xsum += g * ((j - m) + 0.5) * step;  // gradient j sits between samples j and j+1
        }
        if (wsum < 8.0) continue;  // no usable step (no contrast)
        const Vec2 edge_pt = q + (xsum / wsum) * nrm;
        edge_xy.push_back(camera.pixelToNormalised(edge_pt));
      }
      // Robust fit: one line, drop samples far from it (a window that missed the edge), refit.
      const double f_mean = 0.5 * (camera.intrinsics().fx_px + camera.intrinsics().fy_px);
      if (!fitLine(edge_xy, &lines[e])) return res;
      std::vector<double> abs_r;
      for (const Vec2& p : edge_xy)
        abs_r.push_back(std::abs(lines[e].a.dot(p) - lines[e].c) * f_mean);
      std::vector<double> sorted = abs_r;
      std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
      const double keep_px = std::max(3.0 * 1.4826 * sorted[sorted.size() / 2], 0.3);
      std::vector<Vec2> inliers;
      for (std::size_t j = 0; j < edge_xy.size(); ++j) {
        if (abs_r[j] <= keep_px) inliers.push_back(edge_xy[j]);
      }
      if (inliers.size() < std::max<std::size_t>(3, edge_xy.size() / 2)) return res;
      if (!fitLine(inliers, &lines[e])) return res;
      // Residuals in pixels (approximately: normalised distance × focal length).
      for (const Vec2& p : inliers) {
        const double r = (lines[e].a.dot(p) - lines[e].c) * f_mean;
        sq_sum += r * r;
        ++sq_n;
      }
    }
    std::array<Vec2, 4> new_xy;
    for (int i = 0; i < 4; ++i) {
      // Corner i joins edge i-1 (corner i-1 -> i) and edge i (corner i -> i+1).
      if (!intersect(lines[(i + 3) % 4], lines[i], &new_xy[i])) return res;
    }
    for (int i = 0; i < 4; ++i) {
      xy[i] = new_xy[i];
      px[i] = camera.normalisedToPixel(xy[i]);
    }
    edge_rms = sq_n > 0 ? std::sqrt(sq_sum / sq_n) : 0.0;
  }
  // Sanity: the refinement may move a corner by a fraction of the edge only.
  double min_edge = 1e300;
  for (int i = 0; i < 4; ++i)
    min_edge = std::min(min_edge, (corners_in[(i + 1) % 4] - corners_in[i]).norm());
  for (int i = 0; i < 4; ++i) {
    if (!px[i].allFinite() || (px[i] - corners_in[i]).norm() > std::max(2.0, 0.2 * min_edge))
      return res;
  }
  if (!(edge_rms < 1.0)) return res;  // the edges are not straight lines: not a clean fit
  res.ok = true;
  res.corners_px = px;
  res.corners_xy = xy;
  res.edge_rms_px = edge_rms;
  return res;
}

}  // namespace pcvpc::perception
