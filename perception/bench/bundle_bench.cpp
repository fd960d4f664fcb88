// pcvpc_bench bundle_pnp [--radii R1,R2,...] [--seeds N]: the landmark bundle of
// config/scenarios/orbit_post.yaml (four 1.0 m tags on a 1.25 m post) seen from every degree of a
// circle at each radius, 1.5 m above the post's centre, facing it, rendered by the simulator
// (4 DN noise, 0.8 px blur; other radii than the accuracy test's 6 m). Prints
//   - the corner error of each detected tag against its true projected corners, by viewing angle θ
//     (between the tag's normal and the line of sight), and the least-squares fit of
//     log(e² · L) = c − 2k log(cos θ) (e: RMS corner error, L: mean edge [px]), the model behind
//     bundle_weighting = edge_cos4 (w = L cos⁴θ, i.e. k = 2);
//   - the time of solveBundlePose on the frame's tags (1 or 2 tags) and of
//     TagPerception::process with the bundle on and off (one core, one detector thread).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "pcvpc/bench/bench.hpp"
#include "pcvpc/perception/bundle_pose.hpp"
#include "pcvpc/perception/perception_messages.hpp"
#include "pcvpc/perception/tag_perception.hpp"
#include "pcvpc/sim/renderer.hpp"
#include "pcvpc/sim/scenario.hpp"
#include "pcvpc/sim/sim_params.hpp"

namespace {

using pcvpc::model::Quat;
using pcvpc::model::Vec2;
using pcvpc::model::Vec3;
namespace perception = pcvpc::perception;
namespace sim = pcvpc::sim;

perception::PerceptionParams bundleParams(const sim::Landmark& l, bool bundle) {
  perception::PerceptionParams p;
  p.nthreads = 1;
  p.accepted_ids.clear();
  for (const sim::TagSpec& t : l.tags) {
    p.accepted_ids.push_back(t.id);
    p.tag_sizes_m.push_back(t.size_m);
  }
  if (bundle) {
    p.bundle_ids = l.tagIds();
    p.bundle_poses_l = l.tagPosesL();
  }
  return p;
}

struct Bin {
  int n = 0;
  double sum_e2 = 0.0, sum_edge = 0.0;
};

}  // namespace

PCVPC_REGISTER_BENCH(bundle_pnp,
                     "landmark bundle (square post): corner error by viewing angle, joint PnP "
                     "and process() time (p50_ms, p99_ms)") {
  std::vector<double> radii{4.0, 9.0};
  int seeds = 3;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--radii" && i + 1 < argc) {
      radii.clear();
      std::stringstream ss(argv[++i]);
      std::string item;
      while (std::getline(ss, item, ',')) radii.push_back(std::atof(item.c_str()));
    } else if (a == "--seeds" && i + 1 < argc) {
      seeds = std::max(1, std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr, "usage: pcvpc_bench bundle_pnp [--radii R1,R2,...] [--seeds N]\n");
      return 2;
    }
  }
  const bool pinned = pcvpc::bench::pinToOneCore();
  const sim::Scenario sc = sim::loadScenario("orbit_post");
  const sim::Landmark& post = sc.landmarks.front();
  sim::SimParams sp;
  sim::RenderParams rp = sp.render;
  rp.noise_sigma_dn = 4.0;
  rp.blur_sigma_px = 0.8;
  sim::SceneRenderer renderer(sp.camera, rp);
  std::vector<sim::SceneObject> scene;
  for (std::size_t i = 0; i < post.tags.size(); ++i) {
    const sim::LandmarkPose pose = post.tagPose(i);
    scene.push_back({pose.p_w, pose.q_wl, post.tags[i].id, post.tags[i].size_m, 0.0, 0.0});
  }
  const perception::PerceptionParams p_on = bundleParams(post, true);
  perception::TagPerception tp_on(p_on), tp_off(bundleParams(post, false));
  const pcvpc::model::PinholeCamera camera(sp.camera);
  std::map<int, Bin> bins;  // 10° bins of θ
  double sxx = 0, sxy = 0, sx = 0, sy = 0;
  int nfit = 0;
  pcvpc::bench::Samples solve_ms[3], on_ms, off_ms;
  pcvpc::image_t image;
  std::uint64_t seed = 1000;
  for (const double r : radii) {
    for (int deg = 0; deg < 360; ++deg) {
      const double phi = deg * M_PI / 180.0;
      const Vec3 p_wb = post.p_w + Vec3(r * std::cos(phi), r * std::sin(phi), 1.5);
      const Quat q_wb(Eigen::AngleAxisd(phi + M_PI, Vec3::UnitZ()));
      Vec3 p_wc;
      Quat q_wc;
      sim::cameraPoseFromBody(p_wb, q_wb, sp.camera_mount, &p_wc, &q_wc);
      for (int s = 0; s < seeds; ++s) {
        sim::RenderOptions opt;
        opt.noise_seed = ++seed;
        renderer.render(p_wc, q_wc, scene, &image, opt);
        const perception::ImageFrame frame = *perception::frameOf(image);
        pcvpc::bench::Stopwatch sw_off;
        tp_off.process(frame, 0);
        off_ms.add(sw_off.elapsedMs());
        pcvpc::bench::Stopwatch sw_on;
        const perception::TagDetection d = tp_on.process(frame, 0);
        on_ms.add(sw_on.elapsedMs());
        std::vector<perception::BundleObservation> obs;
        for (const perception::TagMeasurement& t : d.tags) {
          const auto it = std::find(p_on.bundle_ids.begin(), p_on.bundle_ids.end(), t.tag_id);
          const auto i = static_cast<std::size_t>(it - p_on.bundle_ids.begin());
          const sim::LandmarkPose tw = post.tagPose(i);
          std::array<Vec2, 4> truth;
          if (!renderer.tagCornersPx(p_wc, q_wc, tw.p_w, tw.q_wl, post.tags[i].size_m, &truth))
            continue;
          double e2 = 0.0;
          for (int j = 0; j < 4; ++j) e2 += 0.25 * (t.corners_px[j] - truth[j]).squaredNorm();
          const Vec3 n_w = tw.q_wl * -Vec3::UnitZ();  // printed side's normal
          const double cth = n_w.dot((p_wc - tw.p_w).normalized());
          const double L = perception::edgeLengthWeight(t.corners_px);
          Bin& b = bins[static_cast<int>(std::acos(std::min(1.0, cth)) * 180.0 / M_PI) / 10];
          ++b.n;
          b.sum_e2 += e2;
          b.sum_edge += L;
          if (e2 > 0.0 && cth > 0.05) {
            const double x = std::log(cth), y = std::log(e2 * L);
            sx += x;
            sy += y;
            sxx += x * x;
            sxy += x * y;
            ++nfit;
          }
          perception::BundleObservation o;
          o.tag = p_on.bundleTags()[i];
          o.corners_px = t.corners_px;
          o.weight = L;
          o.p_c = t.p_lc_c;
          o.q_ct = t.q_ct;
          obs.push_back(o);
        }
        if (obs.empty()) continue;
        pcvpc::bench::Stopwatch sw;
        const perception::BundlePose bp = perception::solveBundlePose(obs, camera);
        const double ms = sw.elapsedMs();
        if (bp.ok) solve_ms[std::min<std::size_t>(obs.size(), 2)].add(ms);
      }
    }
  }
  std::printf("bundle_pnp: orbit_post, radii");
  for (double r : radii) std::printf(" %.1f", r);
  std::printf(" m, %d seeds per degree, 640x480, one core%s\n", seeds,
              pinned ? " (pinned)" : " (not pinned)");
  std::printf("  corner error of the detected tags by viewing angle θ:\n");
  for (const auto& [k, b] : bins) {
    std::printf("    θ %2d-%2d°: %5d tags, RMS corner error %.3f px, mean edge %.1f px\n", 10 * k,
                10 * k + 10, b.n, std::sqrt(b.sum_e2 / b.n), b.sum_edge / b.n);
  }
  const double slope = (nfit * sxy - sx * sy) / (nfit * sxx - sx * sx);
  std::printf("  fit log(e² L) = c + b log(cos θ): b = %.2f (k = -b/2 = %.2f, %d tags)\n", slope,
              -slope / 2.0, nfit);
  pcvpc::bench::JsonLine j;
  j.add("bench", std::string("bundle_pnp")).add("obliquity_k", -slope / 2.0);
  for (int n = 1; n <= 2; ++n) {
    const pcvpc::bench::Samples& s = solve_ms[n];
    std::printf("  solveBundlePose, %d tag%s: %zu solves, p50 %.4f ms  p99 %.4f ms  max %.4f ms\n",
                n, n > 1 ? "s" : " ", s.size(), s.percentile(50), s.percentile(99), s.max());
    j.add("solve" + std::to_string(n) + "_p50_ms", s.percentile(50))
        .add("solve" + std::to_string(n) + "_p99_ms", s.percentile(99));
  }
  std::printf("  process(): bundle on p50 %.3f ms p99 %.3f ms; off p50 %.3f ms p99 %.3f ms\n",
              on_ms.percentile(50), on_ms.percentile(99), off_ms.percentile(50),
              off_ms.percentile(99));
  j.add("process_on_p50_ms", on_ms.percentile(50))
      .add("process_on_p99_ms", on_ms.percentile(99))
      .add("process_off_p50_ms", off_ms.percentile(50))
      .add("process_off_p99_ms", off_ms.percentile(99))
      .add("pinned_one_core", pinned);
  j.print();
  return 0;
}
