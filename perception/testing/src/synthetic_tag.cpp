#include "pcvpc/perception/synthetic_tag.hpp"

#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
#include <apriltag/tag36h11.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

namespace pcvpc::perception::testing {

using model::Quat;
using model::Vec2;
using model::Vec3;

namespace {

/// Tag bitmaps (0 black, 255 white), cached per id.
struct Bitmap {
  int cells = 0;         // total width including the white border [cells]
  int border_cells = 0;  // cells of the black-border square ("width_at_border")
  std::vector<std::uint8_t> px;
};

const Bitmap& bitmapFor(int id) {
  static std::mutex mu;
  static std::vector<std::unique_ptr<Bitmap>> cache(1000);
  std::lock_guard<std::mutex> lock(mu);
  if (!cache.at(static_cast<std::size_t>(id))) {
    apriltag_family_t* tf = tag36h11_create();
    image_u8_t* im = apriltag_to_image(tf, static_cast<std::uint32_t>(id));
    auto b = std::make_unique<Bitmap>();
    b->cells = im->width;
    b->border_cells = tf->width_at_border;
    b->px.resize(static_cast<std::size_t>(im->width * im->height));
    for (int y = 0; y < im->height; ++y) {
      for (int x = 0; x < im->width; ++x) b->px[y * im->width + x] = im->buf[y * im->stride + x];
    }
    image_u8_destroy(im);
    tag36h11_destroy(tf);
    cache[static_cast<std::size_t>(id)] = std::move(b);
  }
  return *cache[static_cast<std::size_t>(id)];
}

}  // namespace

Quat facingCameraQuat(const Vec3& p_c, double yaw_rad, double roll_rad) {
  // Tag z (into the tag) along the line of sight, tag y (down) as close to camera y as possible.
  const Vec3 z = p_c.normalized();
  Vec3 y = Vec3::UnitY() - Vec3::UnitY().dot(z) * z;
  if (y.norm() < 1e-6) y = Vec3::UnitX() - Vec3::UnitX().dot(z) * z;
  y.normalize();
  const Vec3 x = y.cross(z);
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  const Quat q_facing(R);
  // Roll about the line of sight (tag z), then the tilt about the tag's own y axis.
  return (q_facing * Quat(Eigen::AngleAxisd(roll_rad, Vec3::UnitZ())) *
          Quat(Eigen::AngleAxisd(yaw_rad, Vec3::UnitY())))
      .normalized();
}

std::vector<TagView> sampleTagViews(std::uint32_t seed, int count, const TagViewRanges& r) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<TagView> views;
  for (int i = 0; i < count; ++i) {
    TagView v;
    v.distance_m = r.min_distance_m + 0.5 * (u(rng) + 1.0) * (r.max_distance_m - r.min_distance_m);
    const double x = r.max_abs_x * u(rng), y = r.max_abs_y * u(rng);
    v.p_c = v.distance_m * Vec3(x, y, 1.0).normalized();
    v.tilt_rad = r.max_abs_tilt_rad * u(rng);
    v.roll_rad = r.max_abs_roll_rad * u(rng);
    v.q_ct = facingCameraQuat(v.p_c, v.tilt_rad, v.roll_rad);
    views.push_back(v);
  }
  return views;
}

void cameraPoseForView(const TagView& v, const Vec3& p_wl, const Quat& q_wl, Vec3* p_wc,
                       Quat* q_wc) {
  *q_wc = (q_wl * v.q_ct.conjugate()).normalized();
  *p_wc = p_wl - (*q_wc * v.p_c);
}

double minEdgePx(const std::array<Vec2, 4>& c) {
  double m = 1e300;
  for (int i = 0; i < 4; ++i) m = std::min(m, (c[(i + 1) % 4] - c[i]).norm());
  return m;
}

bool trueCornersPx(const SyntheticTagScene& s, std::array<Vec2, 4>* corners_px) {
  const model::PinholeCamera cam(s.camera);
  const double h = 0.5 * s.tag_size_m;
  const Vec3 obj[4] = {Vec3(-h, h, 0), Vec3(h, h, 0), Vec3(h, -h, 0), Vec3(-h, -h, 0)};
  for (int i = 0; i < 4; ++i) {
    if (!cam.project(s.q_ct * obj[i] + s.p_c, &(*corners_px)[i])) return false;
  }
  return true;
}

image_t renderSyntheticTag(const SyntheticTagScene& s) {
  const model::CameraIntrinsics& k = s.camera;
  const model::PinholeCamera cam(k);
  const Bitmap& bm = bitmapFor(s.tag_id);
  const double cell_m = s.tag_size_m / bm.border_cells;
  const double half_total_m = 0.5 * cell_m * bm.cells;  // outer edge of the white border

  cv::Mat img(k.height_px, k.width_px, CV_8U, cv::Scalar(s.background));

  // Plane homography: (a, b, 1) in the tag plane -> λ (x, y, 1) undistorted normalised.
  const Eigen::Matrix3d R = s.q_ct.toRotationMatrix();
  Eigen::Matrix3d H;
  H.col(0) = R.col(0);
  H.col(1) = R.col(1);
  H.col(2) = s.p_c;
  const Eigen::Matrix3d Hinv = H.inverse();

  // Region of interest: bounding box of the projected outer square, sampled densely along its
  // edges (distortion bends them), plus a margin for blur.
  double umin = 1e18, vmin = 1e18, umax = -1e18, vmax = -1e18;
  bool any_in_front = false;
  for (int e = 0; e < 4; ++e) {
    for (int j = 0; j <= 64; ++j) {
      const double f = -1.0 + 2.0 * j / 64.0;
      const double a = (e < 2 ? f : (e == 2 ? -1.0 : 1.0)) * half_total_m;
      const double b = (e < 2 ? (e == 0 ? -1.0 : 1.0) : f) * half_total_m;
      const Vec3 p = R * Vec3(a, b, 0) + s.p_c;
      if (p.z() <= 1e-6) {
        // Part of the tag is behind the camera: fall back to the whole image.
        umin = vmin = -1e18;
        umax = vmax = 1e18;
        continue;
      }
      Vec2 px;
      cam.project(p, &px);
      any_in_front = true;
      umin = std::min(umin, px.x());
      umax = std::max(umax, px.x());
      vmin = std::min(vmin, px.y());
      vmax = std::max(vmax, px.y());
    }
  }
  const int margin = 3;
  const int u0 = static_cast<int>(std::max(0.0, std::floor(umin) - margin));
  const int v0 = static_cast<int>(std::max(0.0, std::floor(vmin) - margin));
  const int u1 = static_cast<int>(std::min<double>(k.width_px - 1, std::ceil(umax) + margin));
  const int v1 = static_cast<int>(std::min<double>(k.height_px - 1, std::ceil(vmax) + margin));

  const int S = std::max(1, s.supersample);
  const bool distorted = cam.hasDistortion();
  if (any_in_front) {
    for (int v = v0; v <= v1; ++v) {
      for (int u = u0; u <= u1; ++u) {
        int sum = 0;
        for (int sy = 0; sy < S; ++sy) {
          for (int sx = 0; sx < S; ++sx) {
            // Sub-pixel ray through the centre of sample (sx, sy) of pixel (u, v).
            const Vec2 px(u - 0.5 + (sx + 0.5) / S, v - 0.5 + (sy + 0.5) / S);
            const Vec2 xy = cam.pixelToNormalised(px);
            const Vec3 ab = Hinv * Vec3(xy.x(), xy.y(), 1.0);
            int g = s.background;
            // A pixel beyond the distortion's fold has no preimage: the lens shows nothing there.
            const bool valid = !distorted || (cam.normalisedToPixel(xy) - px).norm() < 1e-6;
            if (valid && ab.z() > 0.0) {  // the ray meets the plane in front of the camera
              const double a = ab.x() / ab.z(), b = ab.y() / ab.z();
              if (std::abs(a) < half_total_m && std::abs(b) < half_total_m) {
                const int col =
                    std::clamp(static_cast<int>((a + half_total_m) / cell_m), 0, bm.cells - 1);
                const int row =
                    std::clamp(static_cast<int>((b + half_total_m) / cell_m), 0, bm.cells - 1);
                g = bm.px[row * bm.cells + col];
              }
            }
            sum += g;
          }
        }
        img.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>((sum + S * S / 2) / (S * S));
      }
    }
  }
  if (s.blur_sigma_px > 0.0) {
    cv::GaussianBlur(img, img, cv::Size(0, 0), s.blur_sigma_px, s.blur_sigma_px,
                     cv::BORDER_REFLECT);
  }
  if (s.noise_sigma > 0.0) {
    std::mt19937 rng(s.seed);
    std::normal_distribution<double> n(0.0, s.noise_sigma);
    for (int v = 0; v < img.rows; ++v) {
      auto* row = img.ptr<std::uint8_t>(v);
      for (int u = 0; u < img.cols; ++u)
        row[u] = static_cast<std::uint8_t>(std::clamp(std::lround(row[u] + n(rng)), 0L, 255L));
    }
  }

  image_t f{};
  f.utime = s.utime;
  f.seq = s.seq;
  f.width = k.width_px;
  f.height = k.height_px;
  f.stride = k.width_px;
  f.format = "mono8";
  f.fx = k.fx_px;
  f.fy = k.fy_px;
  f.cx = k.cx_px;
  f.cy = k.cy_px;
  const model::PinholeCamera lens(k);
  const std::array<double, 8>& c = lens.lensCoefficients();
  f.distortion_model = static_cast<std::int8_t>(lens.lensModel());
  for (int i = 0; i < 5; ++i)
    f.distortion[i] = lens.lensModel() == model::LensModel::kPlumbBob ? c[i] : 0.0;
  for (int i = 0; i < 8; ++i) f.distortion_ext[i] = c[i];
  f.size = k.width_px * k.height_px;
  f.data.assign(img.data, img.data + f.size);
  return f;
}

}  // namespace pcvpc::perception::testing
