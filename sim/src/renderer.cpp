#include "pcvpc/sim/renderer.hpp"

#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>

namespace pcvpc::sim {

void cameraPoseFromBody(const Vec3& p_wb, const Quat& q_wb, const model::CameraMount& mount,
                        Vec3* p_wc, Quat* q_wc) {
  *p_wc = p_wb + q_wb * mount.p_cb_b;
  *q_wc = (q_wb * mount.q_bc).normalized();
}

std::array<Vec3, 4> squareCornersInL(double edge_m) {
  const double h = 0.5 * edge_m;
  return {Vec3(-h, h, 0.0), Vec3(h, h, 0.0), Vec3(h, -h, 0.0), Vec3(-h, -h, 0.0)};
}

std::array<Vec3, 4> tagCornersInL(double tag_size_m) { return squareCornersInL(tag_size_m); }

namespace {

constexpr int kTile = 16;     // tile edge [px]
constexpr int kSamples = 21;  // Fibonacci lattice with F_8 = 21 points and generator F_7 = 13
constexpr int kNoiseTable = 1 << 16;

/// Sub-pixel sample positions in [0, 1)², a rank-1 Fibonacci lattice: every sample has a distinct
/// x and a distinct y, so axis-aligned edges get 21 coverage levels, and the 2-D discrepancy is
/// low.
struct SamplePattern {
  float sx[kSamples];
  float sy[kSamples];
  SamplePattern() {
    for (int k = 0; k < kSamples; ++k) {
      sx[k] = (static_cast<float>(k) + 0.5f) / kSamples;
      sy[k] = (static_cast<float>((k * 13) % kSamples) + 0.5f) / kSamples;
    }
  }
};
const SamplePattern kPattern;

}  // namespace

struct SceneRenderer::Family {
  apriltag_family_t* tf = nullptr;
  void (*destroy)(apriltag_family_t*) = nullptr;
  explicit Family(const std::string& name) {
    if (name == "tag36h11") {
      tf = tag36h11_create();
      destroy = tag36h11_destroy;
    } else if (name == "tag25h9") {
      tf = tag25h9_create();
      destroy = tag25h9_destroy;
    } else if (name == "tag16h5") {
      tf = tag16h5_create();
      destroy = tag16h5_destroy;
    } else if (name == "tagStandard41h12") {
      tf = tagStandard41h12_create();
      destroy = tagStandard41h12_destroy;
    } else {
      throw std::invalid_argument("SceneRenderer: unknown tag family '" + name + "'");
    }
  }
  ~Family() {
    if (tf) destroy(tf);
  }
  Family(const Family&) = delete;
  Family& operator=(const Family&) = delete;
};

namespace {

/// The landmark plane's regions. Every region returned by classify() is convex (in plane
/// coordinates), so a pixel whose four footprint corners share an id lies wholly in it.
struct LandmarkShape {
  float ht;        // half extent of the tag bitmap (white border included) [m]
  float cell_inv;  // 1 / cell edge [1/m]
  int n;           // bitmap cells per side
  float gi, go;    // half extents of the gate opening and of the gate [m]
  const float* bitmap;
  float gate_level, back_level;

  /// Returns the radiance at plane point (X, Y) (negative: transparent) and a region id.
  inline float classify(float X, float Y, bool front, int* id) const {
    const float ax = std::fabs(X), ay = std::fabs(Y);
    if (ax < ht && ay < ht) {
      if (!front) {
        *id = 1;
        return back_level;
      }
      int cx = static_cast<int>((X + ht) * cell_inv);
      int cy = static_cast<int>((Y + ht) * cell_inv);
      cx = std::min(std::max(cx, 0), n - 1);
      cy = std::min(std::max(cy, 0), n - 1);
      const int c = cy * n + cx;
      *id = 100 + c;
      return bitmap[c];
    }
    const float m = std::max(ax, ay);
    if (m < gi) {  // see-through gap between the tag board and the gate bars: 4 rectangles
      *id = Y <= -ht ? 6 : (Y >= ht ? 7 : (X < 0.0f ? 8 : 9));
      return -1.0f;
    }
    if (m < go) {  // gate bars: 4 rectangles
      *id = Y <= -gi ? 2 : (Y >= gi ? 3 : (X < 0.0f ? 4 : 5));
      return gate_level;
    }
    *id = Y <= -go ? 10 : (Y >= go ? 11 : (X < 0.0f ? 12 : 13));  // outside: 4 convex pieces
    return -1.0f;
  }
};

/// Clips a polygon in C against z > near (Sutherland–Hodgman, one plane).
std::vector<Vec3> clipNear(const std::vector<Vec3>& poly, double near) {
  std::vector<Vec3> out;
  const std::size_t n = poly.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& a = poly[i];
    const Vec3& b = poly[(i + 1) % n];
    const bool ina = a.z() > near, inb = b.z() > near;
    if (ina) out.push_back(a);
    if (ina != inb) {
      const double t = (near - a.z()) / (b.z() - a.z());
      Vec3 p = a + t * (b - a);
      p.z() = near * (1.0 + 1e-9);
      out.push_back(p);
    }
  }
  return out;
}

inline float bilinear(float f00, float f10, float f01, float f11, float sx, float sy) {
  const float a = f00 + (f10 - f00) * sx;
  const float b = f01 + (f11 - f01) * sx;
  return a + (b - a) * sy;
}

}  // namespace

SceneRenderer::SceneRenderer(const model::CameraIntrinsics& intrinsics, const RenderParams& params)
    : k_(intrinsics), camera_(intrinsics), p_(params) {
  width_ = k_.width_px;
  height_ = k_.height_px;
  if (width_ <= 0 || height_ <= 0) throw std::invalid_argument("SceneRenderer: empty image size");
  if (p_.gate_outer_m > 0.0 && 2.0 * p_.gate_bar_m > p_.gate_outer_m) {
    throw std::invalid_argument("SceneRenderer: gate_bar_m larger than gate_outer_m / 2");
  }

  // Tag bitmap from the AprilTag library (0 = black, 255 = white), rows along +y_L.
  family_ = std::make_unique<Family>(p_.tag_family);
  cells_ = 0;
  bitmap(p_.tag_id);  // throws for an id outside the family; sets cells_ and border_cells_

  // Pixel-corner grid through the undistortion of the camera model.
  const int gw = width_ + 1, gh = height_ + 1;
  grid_x_.resize(static_cast<std::size_t>(gw) * gh);
  grid_y_.resize(grid_x_.size());
  std::vector<std::uint8_t> grid_ok(grid_x_.size(), 1);
  for (int j = 0; j < gh; ++j) {
    for (int i = 0; i < gw; ++i) {
      const Vec2 px(i - 0.5, j - 0.5);
      Vec2 xy = camera_.pixelToNormalised(px);
      // Beyond the lens model's reach (strong barrel: the distortion polynomial folds over) the
      // undistortion has no solution; such pixels are outside the image circle and stay black.
      // Also reject solutions on the polynomial's descending branch (radius shrinking outwards).
      const auto outward = [&](const Vec2& p) {
        const Vec2 dir = p.normalized();
        const double r0 = camera_.distort(p).dot(dir),
                     r1 = camera_.distort(p * (1.0 + 1e-4)).dot(dir);
        return r0 > 0.0 && r1 > r0;
      };
      if (camera_.hasDistortion() &&
          (!xy.allFinite() || (camera_.normalisedToPixel(xy) - px).norm() > 1e-3 ||
           (xy.norm() > 1e-6 && !outward(xy)))) {
        grid_ok[j * gw + i] = 0;
        xy = Vec2::Zero();
      }
      grid_x_[j * gw + i] = static_cast<float>(xy.x());
      grid_y_[j * gw + i] = static_cast<float>(xy.y());
    }
  }
  for (int v = 0; v < height_; ++v) {
    for (int u = 0; u < width_; ++u) {
      const int g = v * gw + u;
      if (!grid_ok[g] || !grid_ok[g + 1] || !grid_ok[g + gw] || !grid_ok[g + gw + 1]) {
        dead_pixels_.push_back(v * width_ + u);
      }
    }
  }
  for (int v0 = 0; v0 < height_; v0 += kTile) {
    for (int u0 = 0; u0 < width_; u0 += kTile) {
      Tile t{
          u0,    v0,    std::min(width_, u0 + kTile), std::min(height_, v0 + kTile), 1e30f, -1e30f,
          1e30f, -1e30f};
      for (int j = t.v0; j <= t.v1; ++j) {
        for (int i = t.u0; i <= t.u1; ++i) {
          if (!grid_ok[j * gw + i]) continue;
          const float x = grid_x_[j * gw + i], y = grid_y_[j * gw + i];
          t.xmin = std::min(t.xmin, x);
          t.xmax = std::max(t.xmax, x);
          t.ymin = std::min(t.ymin, y);
          t.ymax = std::max(t.ymax, y);
        }
      }
      tiles_.push_back(t);
    }
  }
  frame_.resize(static_cast<std::size_t>(width_) * height_);

  // Unit Gaussian table (Box–Muller on a fixed-seed mt19937_64: identical on every platform).
  std::mt19937_64 rng(0x5eedc0ffeeULL);
  noise_.resize(kNoiseTable);
  for (int i = 0; i < kNoiseTable; i += 2) {
    const double u1 = (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53;
    const double u2 = static_cast<double>(rng() >> 11) * 0x1.0p-53;
    const double r = std::sqrt(-2.0 * std::log(u1));
    noise_[i] = static_cast<float>(r * std::cos(2.0 * M_PI * u2));
    noise_[i + 1] = static_cast<float>(r * std::sin(2.0 * M_PI * u2));
  }
}

SceneRenderer::~SceneRenderer() = default;

const std::vector<float>& SceneRenderer::bitmap(int tag_id) {
  const auto it = bitmaps_.find(tag_id);
  if (it != bitmaps_.end()) return it->second;
  apriltag_family_t* tf = family_->tf;
  if (tag_id < 0 || static_cast<std::uint32_t>(tag_id) >= tf->ncodes) {
    throw std::invalid_argument("SceneRenderer: tag_id " + std::to_string(tag_id) +
                                " outside family " + p_.tag_family + " (" +
                                std::to_string(tf->ncodes) + " codes)");
  }
  image_u8_t* im = apriltag_to_image(tf, static_cast<std::uint32_t>(tag_id));
  cells_ = im->width;
  border_cells_ = tf->width_at_border;
  std::vector<float>& b = bitmaps_[tag_id];
  b.resize(static_cast<std::size_t>(cells_) * cells_);
  for (int r = 0; r < cells_; ++r) {
    for (int c = 0; c < cells_; ++c) {
      b[r * cells_ + c] = static_cast<float>(
          im->buf[r * im->stride + c] > 127 ? p_.tag_white_level_dn : p_.tag_black_level_dn);
    }
  }
  image_u8_destroy(im);
  return b;
}

SceneObject SceneRenderer::landmarkObject(const Vec3& p_wl, const Quat& q_wl) const {
  SceneObject o;
  o.p_w = p_wl;
  o.q_w = q_wl;
  o.tag_id = p_.tag_id;
  o.tag_size_m = p_.tag_size_m;
  if (p_.gate_outer_m > 0.0) {
    o.gate_outer_m = p_.gate_outer_m;
    o.gate_inner_m = 2.0 * (0.5 * p_.gate_outer_m - p_.gate_bar_m);  // exact: half of it is used
  }
  return o;
}

image_t SceneRenderer::render(const Vec3& p_wc, const Quat& q_wc, const Vec3& p_wl,
                              const Quat& q_wl, const RenderOptions& options) {
  image_t img;
  img.utime = 0;
  img.seq = 0;
  render(p_wc, q_wc, p_wl, q_wl, &img, options);
  return img;
}

image_t SceneRenderer::render(const Vec3& p_wc, const Quat& q_wc,
                              const std::vector<SceneObject>& scene, const RenderOptions& options) {
  image_t img;
  img.utime = 0;
  img.seq = 0;
  render(p_wc, q_wc, scene, &img, options);
  return img;
}

void SceneRenderer::render(const Vec3& p_wc, const Quat& q_wc, const Vec3& p_wl, const Quat& q_wl,
                           image_t* img, const RenderOptions& options) {
  render(p_wc, q_wc, std::vector<SceneObject>{landmarkObject(p_wl, q_wl)}, img, options);
}

void SceneRenderer::render(const Vec3& p_wc, const Quat& q_wc_in,
                           const std::vector<SceneObject>& scene, image_t* img,
                           const RenderOptions& options) {
  const Quat q_wc = q_wc_in.normalized();
  const int W = width_, H = height_, gw = width_ + 1;
  img->width = W;
  img->height = H;
  img->stride = W;
  img->format = "mono8";
  img->fx = k_.fx_px;
  img->fy = k_.fy_px;
  img->cx = k_.cx_px;
  img->cy = k_.cy_px;
  // The lens: the model (LensModel's values are image_t's), its coefficients in OpenCV order, and
  // the plumb-bob ones in distortion[5] (zero for the other models).
  const std::array<double, 8>& lens = camera_.lensCoefficients();
  img->distortion_model = static_cast<std::int8_t>(camera_.lensModel());
  for (int i = 0; i < 5; ++i)
    img->distortion[i] = camera_.lensModel() == model::LensModel::kPlumbBob ? lens[i] : 0.0;
  for (int i = 0; i < 8; ++i) img->distortion_ext[i] = lens[i];
  img->size = W * H;
  img->data.resize(static_cast<std::size_t>(img->size));
  if (options.blank) {
    std::fill(img->data.begin(), img->data.end(), 0);
    return;
  }

  const float* gx = grid_x_.data();
  const float* gy = grid_y_.data();
  float* frame = frame_.data();
  const SamplePattern& sp = kPattern;

  // ---- Ground / sky: a ray (x, y, 1) in C looks up when its world z component is positive.
  const Eigen::Matrix3d R_wc = q_wc.toRotationMatrix();
  const float zx = static_cast<float>(R_wc(2, 0)), zy = static_cast<float>(R_wc(2, 1)),
              zc = static_cast<float>(R_wc(2, 2));
  const float sky = static_cast<float>(p_.sky_level_dn);
  const float ground = static_cast<float>(p_.ground_level_dn);
  for (const Tile& t : tiles_) {
    if (t.xmin > t.xmax) {  // no pixel of the tile is reachable through the lens
      for (int v = t.v0; v < t.v1; ++v) std::fill(frame + v * W + t.u0, frame + v * W + t.u1, 0.0f);
      continue;
    }
    const float z0 = zx * t.xmin + zy * t.ymin + zc, z1 = zx * t.xmax + zy * t.ymin + zc,
                z2 = zx * t.xmin + zy * t.ymax + zc, z3 = zx * t.xmax + zy * t.ymax + zc;
    const float zmin = std::min(std::min(z0, z1), std::min(z2, z3));
    const float zmax = std::max(std::max(z0, z1), std::max(z2, z3));
    if (zmin > 0.0f || zmax <= 0.0f) {
      const float val = zmin > 0.0f ? sky : ground;
      for (int v = t.v0; v < t.v1; ++v) std::fill(frame + v * W + t.u0, frame + v * W + t.u1, val);
      continue;
    }
    for (int v = t.v0; v < t.v1; ++v) {
      for (int u = t.u0; u < t.u1; ++u) {
        const int g = v * gw + u;
        const float z00 = zx * gx[g] + zy * gy[g] + zc;
        const float z10 = zx * gx[g + 1] + zy * gy[g + 1] + zc;
        const float z01 = zx * gx[g + gw] + zy * gy[g + gw] + zc;
        const float z11 = zx * gx[g + gw + 1] + zy * gy[g + gw + 1] + zc;
        const bool a = z00 > 0.0f, b = z10 > 0.0f, c = z01 > 0.0f, d = z11 > 0.0f;
        float val;
        if (a == b && a == c && a == d) {
          val = a ? sky : ground;
        } else {
          int up = 0;
          for (int k = 0; k < kSamples; ++k) {
            up += bilinear(z00, z10, z01, z11, sp.sx[k], sp.sy[k]) > 0.0f ? 1 : 0;
          }
          const float cov = static_cast<float>(up) / kSamples;
          val = cov * sky + (1.0f - cov) * ground;
        }
        frame[v * W + u] = val;
      }
    }
  }

  // ---- Scene objects, farthest first (painter's order: a nearer object covers a farther one,
  // and its anti-aliased edges blend over what is already drawn).
  if (options.draw_landmark) {
    std::vector<std::pair<double, const SceneObject*>> order;
    for (const SceneObject& obj : scene) order.emplace_back((obj.p_w - p_wc).norm(), &obj);
    std::stable_sort(order.begin(), order.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    for (const auto& entry : order) drawObject(*entry.second, p_wc, q_wc);
  }

  for (int i : dead_pixels_) frame[i] = 0.0f;  // outside the lens's image circle

  // ---- Optics and sensor: blur, exposure, noise, quantisation.
  if (p_.blur_sigma_px > 0.0) {
    cv::Mat m(H, W, CV_32F, frame);
    cv::GaussianBlur(m, m, cv::Size(0, 0), p_.blur_sigma_px, p_.blur_sigma_px,
                     cv::BORDER_REPLICATE);
  }
  const float gain = static_cast<float>(p_.exposure_gain);
  const float offset = static_cast<float>(p_.exposure_offset_dn) + 0.5f;  // + 0.5: round
  const float sigma = static_cast<float>(p_.noise_sigma_dn);
  std::uint8_t* out = img->data.data();
  std::mt19937_64 rng(options.noise_seed);
  for (int v = 0; v < H; ++v) {
    const float* row = frame + v * W;
    std::uint8_t* orow = out + v * W;
    if (sigma > 0.0f) {
      const float* nz = noise_.data() + rng() % static_cast<std::uint64_t>(kNoiseTable - W);
      for (int u = 0; u < W; ++u) {
        const float val = gain * row[u] + offset + sigma * nz[u];
        orow[u] = static_cast<std::uint8_t>(std::min(255.0f, std::max(0.0f, val)));
      }
    } else {
      for (int u = 0; u < W; ++u) {
        const float val = gain * row[u] + offset;
        orow[u] = static_cast<std::uint8_t>(std::min(255.0f, std::max(0.0f, val)));
      }
    }
  }
}

void SceneRenderer::drawObject(const SceneObject& obj, const Vec3& p_wc, const Quat& q_wc) {
  const int W = width_, gw = width_ + 1;
  const float* gx = grid_x_.data();
  const float* gy = grid_y_.data();
  float* frame = frame_.data();
  const SamplePattern& sp = kPattern;
  // The object's plane z_L = 0 (L: the object's frame): camera centre o in L, ray d = R_lc (x, y,
  // 1); the plane point is o + t d with t = -o_z / d_z (t is also the camera depth z_C because the
  // ray has z_C = 1).
  const Quat q_wl = obj.q_w.normalized();
  const Vec3 o = q_wl.conjugate() * (p_wc - obj.p_w);
  const Eigen::Matrix3d R_lc = (q_wl.conjugate() * q_wc).toRotationMatrix();
  const bool has_tag = obj.tag_id >= 0 && obj.tag_size_m > 0.0;
  const bool has_gate = obj.gate_outer_m > 0.0;
  if ((has_tag || has_gate) && std::fabs(o.z()) > 1e-9) {
    const bool front = o.z() < 0.0;  // the printed side faces -z_L
    const double ht = has_tag ? 0.5 * obj.tag_size_m * cells_ / border_cells_ : 0.0;
    const double go = has_gate ? std::max(0.5 * obj.gate_outer_m, ht) : ht;
    const double gi = has_gate ? std::max(0.5 * obj.gate_inner_m, ht) : ht;
    LandmarkShape shape{static_cast<float>(ht),
                        has_tag ? static_cast<float>(cells_ / (2.0 * ht)) : 0.0f,
                        cells_,
                        static_cast<float>(gi),
                        static_cast<float>(go),
                        has_tag ? bitmap(obj.tag_id).data() : nullptr,
                        static_cast<float>(p_.gate_level_dn),
                        static_cast<float>(p_.tag_back_level_dn)};

    // Normalised-image bounding box of the landmark square clipped to the near plane.
    std::vector<Vec3> poly;
    const Eigen::Matrix3d R_cl = R_lc.transpose();
    for (const Vec3& c : squareCornersInL(2.0 * go)) poly.push_back(R_cl * (c - o));
    poly = clipNear(poly, p_.near_plane_m);
    if (poly.size() >= 3) {
      double bx0 = 1e300, bx1 = -1e300, by0 = 1e300, by1 = -1e300;
      for (const Vec3& pc : poly) {
        bx0 = std::min(bx0, pc.x() / pc.z());
        bx1 = std::max(bx1, pc.x() / pc.z());
        by0 = std::min(by0, pc.y() / pc.z());
        by1 = std::max(by1, pc.y() / pc.z());
      }
      // Homography rows acting on (x, y, 1): X_h, Y_h, W_h with (X, Y) = (X_h, Y_h) / W_h.
      const Eigen::RowVector3d a2 = R_lc.row(2);
      const Eigen::RowVector3d hx = o.x() * a2 - o.z() * R_lc.row(0);
      const Eigen::RowVector3d hy = o.y() * a2 - o.z() * R_lc.row(1);
      const float h00 = static_cast<float>(hx[0]), h01 = static_cast<float>(hx[1]),
                  h02 = static_cast<float>(hx[2]);
      const float h10 = static_cast<float>(hy[0]), h11 = static_cast<float>(hy[1]),
                  h12 = static_cast<float>(hy[2]);
      const float h20 = static_cast<float>(a2[0]), h21 = static_cast<float>(a2[1]),
                  h22 = static_cast<float>(a2[2]);
      const float moz = static_cast<float>(-o.z());
      const float near = static_cast<float>(p_.near_plane_m);
      // Classifies a normalised ray; id 0 = not on the drawable part of the plane.
      auto classifyRay = [&](float x, float y, int* id) -> float {
        const float wh = h20 * x + h21 * y + h22;
        const float depth = moz / wh;  // camera depth of the plane point
        if (!(depth > near)) {
          *id = 0;
          return -1.0f;
        }
        const float iw = 1.0f / wh;
        return shape.classify((h00 * x + h01 * y + h02) * iw, (h10 * x + h11 * y + h12) * iw, front,
                              id);
      };

      std::vector<int> ids((kTile + 1) * (kTile + 1));
      std::vector<float> vals(ids.size());
      for (const Tile& t : tiles_) {
        if (t.xmax < bx0 || t.xmin > bx1 || t.ymax < by0 || t.ymin > by1) continue;
        {
          // The tile's normalised bbox is convex and maps projectively into the plane, so when its
          // four corners fall in one (convex) drawable region the whole tile does.
          int c0, c1, c2, c3;
          const float v0 = classifyRay(t.xmin, t.ymin, &c0);
          classifyRay(t.xmax, t.ymin, &c1);
          classifyRay(t.xmin, t.ymax, &c2);
          classifyRay(t.xmax, t.ymax, &c3);
          if (c0 != 0 && c0 == c1 && c0 == c2 && c0 == c3) {
            if (v0 >= 0.0f) {
              for (int v = t.v0; v < t.v1; ++v) {
                std::fill(frame + v * W + t.u0, frame + v * W + t.u1, v0);
              }
            }
            continue;
          }
        }
        const int tw = t.u1 - t.u0 + 1;
        for (int j = t.v0; j <= t.v1; ++j) {
          for (int i = t.u0; i <= t.u1; ++i) {
            const int g = j * gw + i;
            const int l = (j - t.v0) * tw + (i - t.u0);
            vals[l] = classifyRay(gx[g], gy[g], &ids[l]);
          }
        }
        for (int v = t.v0; v < t.v1; ++v) {
          for (int u = t.u0; u < t.u1; ++u) {
            const int l = (v - t.v0) * tw + (u - t.u0);
            const int id = ids[l];
            float& out = frame[v * W + u];
            if (id == ids[l + 1] && id == ids[l + tw] && id == ids[l + tw + 1]) {
              if (vals[l] >= 0.0f) out = vals[l];
              continue;
            }
            const int g = v * gw + u;
            const float x00 = gx[g], x10 = gx[g + 1], x01 = gx[g + gw], x11 = gx[g + gw + 1];
            const float y00 = gy[g], y10 = gy[g + 1], y01 = gy[g + gw], y11 = gy[g + gw + 1];
            const float bg = out;
            float sum = 0.0f;
            for (int k = 0; k < kSamples; ++k) {
              const float x = bilinear(x00, x10, x01, x11, sp.sx[k], sp.sy[k]);
              const float y = bilinear(y00, y10, y01, y11, sp.sx[k], sp.sy[k]);
              int sid;
              const float val = classifyRay(x, y, &sid);
              sum += val >= 0.0f ? val : bg;
            }
            out = sum / kSamples;
          }
        }
      }
    }
  }
}

bool SceneRenderer::projectL(const Vec3& p_L, const Vec3& p_wc, const Quat& q_wc, const Vec3& p_wl,
                             const Quat& q_wl, Vec2* px) const {
  const Vec3 p_c = q_wc.normalized().conjugate() * (q_wl.normalized() * p_L + p_wl - p_wc);
  if (!(p_c.z() > p_.near_plane_m)) return false;
  return camera_.project(p_c, px);
}

bool SceneRenderer::tagCornersPx(const Vec3& p_wc, const Quat& q_wc, const Vec3& p_wl,
                                 const Quat& q_wl, std::array<Vec2, 4>* corners_px) const {
  const auto corners = tagCornersInL(p_.tag_size_m);
  bool ok = true;
  for (int i = 0; i < 4; ++i)
    ok = projectL(corners[i], p_wc, q_wc, p_wl, q_wl, &(*corners_px)[i]) && ok;
  return ok;
}

bool SceneRenderer::tagCenterPx(const Vec3& p_wc, const Quat& q_wc, const Vec3& p_wl,
                                const Quat& q_wl, Vec2* center_px) const {
  return projectL(Vec3::Zero(), p_wc, q_wc, p_wl, q_wl, center_px);
}

bool SceneRenderer::gateCornersPx(const Vec3& p_wc, const Quat& q_wc, const Vec3& p_wl,
                                  const Quat& q_wl, std::array<Vec2, 4>* outer_px,
                                  std::array<Vec2, 4>* inner_px) const {
  if (!(p_.gate_outer_m > 0.0)) return false;
  const auto outer = squareCornersInL(p_.gate_outer_m);
  const auto inner = squareCornersInL(p_.gate_outer_m - 2.0 * p_.gate_bar_m);
  bool ok = true;
  for (int i = 0; i < 4; ++i) {
    ok = projectL(outer[i], p_wc, q_wc, p_wl, q_wl, &(*outer_px)[i]) && ok;
    ok = projectL(inner[i], p_wc, q_wc, p_wl, q_wl, &(*inner_px)[i]) && ok;
  }
  return ok;
}

bool SceneRenderer::tagCornersPx(const Vec3& p_wc, const Quat& q_wc, const Vec3& p_wt,
                                 const Quat& q_wt, double tag_size_m,
                                 std::array<Vec2, 4>* corners_px) const {
  const auto corners = tagCornersInL(tag_size_m);
  bool ok = true;
  for (int i = 0; i < 4; ++i)
    ok = projectL(corners[i], p_wc, q_wc, p_wt, q_wt, &(*corners_px)[i]) && ok;
  return ok;
}

bool SceneRenderer::tagInView(const Vec3& p_wc, const Quat& q_wc, const Vec3& p_wt,
                              const Quat& q_wt, double tag_size_m) const {
  std::array<Vec2, 4> c;
  if (!tagCornersPx(p_wc, q_wc, p_wt, q_wt, tag_size_m, &c)) return false;
  for (const Vec2& px : c) {
    if (!camera_.inImage(px)) return false;
  }
  return true;
}

bool SceneRenderer::tagInView(const Vec3& p_wc, const Quat& q_wc, const Vec3& p_wl,
                              const Quat& q_wl) const {
  std::array<Vec2, 4> c;
  if (!tagCornersPx(p_wc, q_wc, p_wl, q_wl, &c)) return false;
  for (const Vec2& px : c) {
    if (!camera_.inImage(px)) return false;
  }
  return true;
}

}  // namespace pcvpc::sim
