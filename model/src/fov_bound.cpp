#include "pcvpc/model/fov_bound.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <vector>

namespace pcvpc::model {

namespace {

std::string pairText(const Vec2& v) {
  char b[64];
  std::snprintf(b, sizeof b, "(%.4f, %.4f)", v.x(), v.y());
  return b;
}

}  // namespace

LensFovBound lensFovBound(const PinholeCamera& camera, const Vec2& s_min, const Vec2& s_max,
                          double step_px) {
  const CameraIntrinsics& k = camera.intrinsics();
  const Vec2 centre = 0.5 * (s_min + s_max);
  const Vec2 half = 0.5 * (s_max - s_min);
  if (!(step_px > 0.0)) throw std::invalid_argument("lensFovBound: step_px must be > 0");

  // The border, undistorted, relative to the centre (pinhole image of rays in front only).
  const double u0 = -0.5, u1 = k.width_px - 0.5, v0 = -0.5, v1 = k.height_px - 0.5;
  std::vector<Vec2> d;  // |offset| from the centre per border sample
  const auto add = [&](double u, double v) {
    const Vec3 ray = camera.unproject(Vec2(u, v));
    if (!ray.allFinite() || !(ray.z() > 1e-12)) return;
    const Vec2 s(ray.x() / ray.z(), ray.y() / ray.z());
    d.emplace_back(std::abs(s.x() - centre.x()), std::abs(s.y() - centre.y()));
  };
  const int nu = static_cast<int>(std::ceil((u1 - u0) / step_px));
  const int nv = static_cast<int>(std::ceil((v1 - v0) / step_px));
  for (int i = 0; i <= nu; ++i) {
    const double u = u0 + (u1 - u0) * i / nu;
    add(u, v0);
    add(u, v1);
  }
  for (int j = 0; j <= nv; ++j) {
    const double v = v0 + (v1 - v0) * j / nv;
    add(u0, v);
    add(u1, v);
  }
  // The centre must see: its ray inside the image.
  const Vec2 c_px = camera.normalisedToPixel(centre);
  if (!c_px.allFinite() || !camera.inImage(c_px)) {
    throw std::invalid_argument("lensFovBound: the FOV bound's centre " + pairText(centre) +
                                " is outside the image");
  }

  // Largest a·b with no sample strictly inside |dx| < a, |dy| < b: sweep a over the samples'
  // |dx| in ascending order; b(a) = min |dy| of the samples with |dx| < a.
  const auto largest = [&d](double a_cap, double b_cap) {
    std::vector<Vec2> s = d;
    std::sort(s.begin(), s.end(), [](const Vec2& p, const Vec2& q) { return p.x() < q.x(); });
    Vec2 best(0, 0);
    double b = b_cap;
    std::size_t i = 0;
    while (true) {
      // Candidate a: the next sample's |dx| (a rectangle up to it excludes it), or the cap.
      const double a = i < s.size() ? std::min(s[i].x(), a_cap) : a_cap;
      if (!std::isfinite(a)) break;  // every sample inside: no wider rectangle exists
      if (a * b > best.x() * best.y()) best = Vec2(a, b);
      if (i >= s.size() || s[i].x() >= a_cap) break;
      // Widening past this sample brings it in: b must stay at or below its |dy|.
      const double x = s[i].x();
      for (; i < s.size() && s[i].x() == x; ++i) b = std::min(b, s[i].y());
    }
    return best;
  };
  LensFovBound out;
  const double inf = std::numeric_limits<double>::infinity();
  out.lens_half_width = largest(inf, inf);
  const Vec2 h = largest(half.x(), half.y());
  out.s_min = centre - h;
  out.s_max = centre + h;
  out.clamped = (h - half).cwiseAbs().maxCoeff() > 1e-12;
  if (out.clamped) {
    out.warning = "FOV bound s_min " + pairText(s_min) + ", s_max " + pairText(s_max) +
                  " reaches outside the " + lensModelName(camera.lensModel()) +
                  " lens's undistorted image: clamped to s_min " + pairText(out.s_min) +
                  ", s_max " + pairText(out.s_max);
  }
  return out;
}

}  // namespace pcvpc::model
