// pcvpc_bench perception [--views N] [--noise DN] [--blur PX] [--distortion] [--decimate F]
//                        [--refine off|distorted|always] [--pose ippe|apriltag] [--sweep]:
// AprilTag detection + PnP (TagPerception::process) on 640x480 frames rendered by the simulator
// (gate, tag, sky/ground) at several distances, plus frames without the tag, on one core with one
// detector thread. Each frame is rendered just before it is processed; only process() is timed.
// --sweep prints accuracy and speed for a grid of detector settings (the measurements behind
// config/perception.yaml) and then runs the default.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include "pcvpc/bench/bench.hpp"
#include "pcvpc/perception/perception_messages.hpp"
#include "pcvpc/perception/synthetic_tag.hpp"
#include "pcvpc/perception/tag_perception.hpp"
#include "pcvpc/sim/renderer.hpp"

namespace {

using pcvpc::model::Quat;
using pcvpc::model::Vec2;
using pcvpc::model::Vec3;
namespace perception = pcvpc::perception;

const Vec3 kLandmarkW(6.0, 0.0, 3.0);
const Quat kLandmarkQ(0.5, -0.5, 0.5, -0.5);

struct Frame {
  Vec3 p_wc{0, 0, 0};
  Quat q_wc{1, 0, 0, 0};
  std::uint64_t noise_seed = 0;
  double distance_m = 0.0;  // 0: no tag in view
  Vec3 p_c{0, 0, 0};
};

struct Group {
  double distance_m;
  std::vector<Frame> frames;
};

/// Views at fixed distances (bearing across the FOV, roll ±60°, tilt ±40°) with the whole tag in
/// the image and edges ≥ 24 px, and a group of frames with the camera turned away from the tag.
std::vector<Group> makeViews(int views_per_distance, pcvpc::sim::SceneRenderer& renderer) {
  std::vector<Group> groups;
  std::uint64_t seed = 1;
  for (const double d : {1.5, 3.0, 5.0, 8.0, 11.0}) {
    Group g{d, {}};
    perception::testing::TagViewRanges r;
    r.min_distance_m = r.max_distance_m = d;
    for (const auto& v : perception::testing::sampleTagViews(static_cast<std::uint32_t>(100 * d),
                                                             20 * views_per_distance, r)) {
      if (static_cast<int>(g.frames.size()) >= views_per_distance) break;
      Vec3 p_wc;
      Quat q_wc;
      perception::testing::cameraPoseForView(v, kLandmarkW, kLandmarkQ, &p_wc, &q_wc);
      std::array<Vec2, 4> c;
      if (!renderer.tagInView(p_wc, q_wc, kLandmarkW, kLandmarkQ) ||
          !renderer.tagCornersPx(p_wc, q_wc, kLandmarkW, kLandmarkQ, &c) ||
          perception::testing::minEdgePx(c) < 24.0)
        continue;
      Frame f;
      f.p_wc = p_wc;
      f.q_wc = q_wc;
      f.noise_seed = seed++;
      f.distance_m = d;
      f.p_c = v.p_c;
      g.frames.push_back(std::move(f));
    }
    groups.push_back(std::move(g));
  }
  // No tag: the camera looks 90–180° away from the landmark (sky, ground, horizon).
  Group none{0.0, {}};
  for (int i = 0; i < views_per_distance; ++i) {
    const double yaw = M_PI * (0.5 + 0.5 * i / std::max(1, views_per_distance - 1));
    const Vec3 p_wb(-2.0, 0.5 * i - 3.0, 3.0);
    const Quat q_wb(Eigen::AngleAxisd(yaw, Vec3::UnitZ()) *
                    Eigen::AngleAxisd(0.2 * std::sin(i), Vec3::UnitY()));
    Vec3 p_wc;
    Quat q_wc;
    pcvpc::sim::cameraPoseFromBody(p_wb, q_wb, pcvpc::model::CameraMount(), &p_wc, &q_wc);
    Frame f;
    f.p_wc = p_wc;
    f.q_wc = q_wc;
    f.noise_seed = seed++;
    none.frames.push_back(f);
  }
  groups.push_back(std::move(none));
  return groups;
}

/// CPU time of this thread [ms]: the compute cost without time lost to other processes (the
/// wall-clock percentiles are the headline; this tells contention apart on a shared machine).
double threadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

struct Result {
  pcvpc::bench::Samples ms, cpu_ms, bearing_deg, distance_pct;
  int tag_frames = 0, detected = 0, false_detections = 0;
};

/// Renders each frame (not timed) and times TagPerception::process on it.
Result run(const std::vector<Group>& groups, pcvpc::sim::SceneRenderer& renderer,
           const perception::PerceptionParams& p, int passes, bool print_groups) {
  perception::TagPerception tp(p);
  Result all;
  pcvpc::image_t image;
  for (const Group& g : groups) {
    pcvpc::bench::Samples ms;
    for (int pass = 0; pass < passes; ++pass) {
      for (const Frame& f : g.frames) {
        pcvpc::sim::RenderOptions o;
        o.noise_seed = f.noise_seed;
        renderer.render(f.p_wc, f.q_wc, kLandmarkW, kLandmarkQ, &image, o);
        const perception::ImageFrame view = *perception::frameOf(image);
        const double cpu0 = threadCpuMs();
        pcvpc::bench::Stopwatch sw;
        const perception::TagDetection m = tp.process(view, 0);
        const double t = sw.elapsedMs();
        all.cpu_ms.add(threadCpuMs() - cpu0);
        ms.add(t);
        all.ms.add(t);
        if (pass > 0) continue;
        if (f.distance_m == 0.0) {
          all.false_detections += m.detected ? 1 : 0;
          continue;
        }
        ++all.tag_frames;
        if (!m.detected) continue;
        ++all.detected;
        const Vec3& b = m.bearing_c;
        all.bearing_deg.add(std::atan2(b.cross(f.p_c).norm(), b.dot(f.p_c)) * 180.0 / M_PI);
        all.distance_pct.add(100.0 * std::abs(m.distance_m - f.distance_m) / f.distance_m);
      }
    }
    if (print_groups) {
      if (g.distance_m > 0.0)
        std::printf("  d = %4.1f m: %3zu frames  p50 %.3f ms  p99 %.3f ms  max %.3f ms\n",
                    g.distance_m, g.frames.size(), ms.percentile(50), ms.percentile(99), ms.max());
      else
        std::printf("  no tag  : %3zu frames  p50 %.3f ms  p99 %.3f ms  max %.3f ms\n",
                    g.frames.size(), ms.percentile(50), ms.percentile(99), ms.max());
    }
  }
  return all;
}

void printResult(const char* label, const Result& r) {
  std::printf(
      "%-34s detect %5.1f %%  bearing err p50 %.4f max %.4f deg  distance err p50 %.3f max %.3f %% "
      " "
      "time p50 %.3f p99 %.3f ms\n",
      label, r.tag_frames ? 100.0 * r.detected / r.tag_frames : 0.0, r.bearing_deg.percentile(50),
      r.bearing_deg.max(), r.distance_pct.percentile(50), r.distance_pct.max(), r.ms.percentile(50),
      r.ms.percentile(99));
}

}  // namespace

PCVPC_REGISTER_BENCH(perception,
                     "AprilTag detection + PnP on one 640x480 frame (p50_ms, p99_ms, rss_mb)") {
  int views = 40;
  bool sweep = false;
  pcvpc::sim::RenderParams rp;
  pcvpc::model::CameraIntrinsics k;
  perception::PerceptionParams p;
  p.nthreads = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--views" && i + 1 < argc)
      views = std::max(1, std::atoi(argv[++i]));
    else if (a == "--noise" && i + 1 < argc)
      rp.noise_sigma_dn = std::atof(argv[++i]);
    else if (a == "--blur" && i + 1 < argc)
      rp.blur_sigma_px = std::atof(argv[++i]);
    else if (a == "--distortion")
      k.distortion = {-0.28, 0.07, 0.0005, -0.0003, 0.0};
    else if (a == "--decimate" && i + 1 < argc)
      p.quad_decimate = std::atof(argv[++i]);
    else if (a == "--refine" && i + 1 < argc)
      p.refine_corners = argv[++i];
    else if (a == "--pose" && i + 1 < argc)
      p.pose_method = argv[++i];
    else if (a == "--sweep")
      sweep = true;
    else {
      std::fprintf(
          stderr,
          "usage: pcvpc_bench perception [--views N] [--noise DN] [--blur PX] [--distortion] "
          "[--decimate F] [--refine off|distorted|always] [--pose ippe|apriltag] [--sweep]\n");
      return 2;
    }
  }
  const bool pinned = pcvpc::bench::pinToOneCore();
  pcvpc::sim::SceneRenderer renderer(k, rp);
  const std::vector<Group> groups = makeViews(views, renderer);
  std::printf(
      "perception: 640x480, %d views per distance + %d without the tag, noise %.1f DN, "
      "blur %.1f px, distortion %s, one core%s\n",
      views, views, rp.noise_sigma_dn, rp.blur_sigma_px, k.distortion[0] != 0.0 ? "on" : "off",
      pinned ? " (pinned)" : " (not pinned)");

  if (sweep) {
    struct Setting {
      const char* label;
      double decimate;
      const char* refine;
      const char* pose;
      bool lm;
      int white_black_diff;
    };
    const Setting settings[] = {
        {"decimate 1   refine always ippe+lm", 1.0, "always", "ippe", true, 50},
        {"decimate 1.5 refine always ippe+lm", 1.5, "always", "ippe", true, 50},
        {"decimate 2   refine always ippe+lm", 2.0, "always", "ippe", true, 50},
        {"decimate 3   refine always ippe+lm", 3.0, "always", "ippe", true, 50},
        {"decimate 4   refine always ippe+lm", 4.0, "always", "ippe", true, 50},
        {"decimate 2   refine off    ippe+lm", 2.0, "off", "ippe", true, 50},
        {"decimate 2   refine always ippe", 2.0, "always", "ippe", false, 50},
        {"decimate 2   refine always apriltag", 2.0, "always", "apriltag", false, 50},
        {"decimate 2   white_black_diff 5", 2.0, "always", "ippe", true, 5},
        {"decimate 2   white_black_diff 20", 2.0, "always", "ippe", true, 20},
        {"decimate 2   white_black_diff 40", 2.0, "always", "ippe", true, 40},
    };
    for (const Setting& s : settings) {
      perception::PerceptionParams q = p;
      q.quad_decimate = s.decimate;
      q.refine_corners = s.refine;
      q.pose_method = s.pose;
      q.pose_refine_lm = s.lm;
      q.quad_min_white_black_diff = s.white_black_diff;
      printResult(s.label, run(groups, renderer, q, 1, false));
    }
  }

  run(groups, renderer, p, 1, false);  // warm-up (allocations, caches)
  const Result r = run(groups, renderer, p, 3, true);
  printResult("all frames", r);
  std::printf("p50 %.3f ms  p90 %.3f ms  p99 %.3f ms  max %.3f ms; false detections %d\n",
              r.ms.percentile(50), r.ms.percentile(90), r.ms.percentile(99), r.ms.max(),
              r.false_detections);
  std::printf("thread CPU time: p50 %.3f ms  p90 %.3f ms  p99 %.3f ms  max %.3f ms\n",
              r.cpu_ms.percentile(50), r.cpu_ms.percentile(90), r.cpu_ms.percentile(99),
              r.cpu_ms.max());
  pcvpc::bench::JsonLine j;
  j.add("bench", std::string("perception"))
      .add("frames", static_cast<int>(r.ms.size()))
      .add("quad_decimate", p.quad_decimate)
      .add("noise_dn", rp.noise_sigma_dn)
      .add("blur_px", rp.blur_sigma_px)
      .add("distortion", k.distortion[0] != 0.0)
      .add("detected_pct", r.tag_frames ? 100.0 * r.detected / r.tag_frames : 0.0)
      .add("bearing_err_max_deg", r.bearing_deg.max())
      .add("distance_err_max_pct", r.distance_pct.max())
      .add("p50_ms", r.ms.percentile(50))
      .add("p90_ms", r.ms.percentile(90))
      .add("p99_ms", r.ms.percentile(99))
      .add("max_ms", r.ms.max())
      .add("cpu_p50_ms", r.cpu_ms.percentile(50))
      .add("cpu_p99_ms", r.cpu_ms.percentile(99))
      .add("target_p50_ms", 5.0)
      .add("target_p99_ms", 10.0)
      .add("pinned_one_core", pinned)
      .add("rss_mb", pcvpc::bench::peakRssMb())
      .add("target_rss_mb", 80.0);
  j.print();
  return 0;
}

namespace {

/// Four gates side by side 8 m ahead, each with a 0.8 m tag (ids 1..4) on a panel 1.55 m above
/// its opening's centre, yawed alternately ±20°; `n` of them (from the left).
std::vector<pcvpc::sim::SceneObject> gateRow(int n) {
  std::vector<pcvpc::sim::SceneObject> scene;
  for (int i = 0; i < n; ++i) {
    const double yaw = (i % 2 == 0 ? 20.0 : -20.0) * M_PI / 180.0;
    const Quat q_wl = (Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ())) * kLandmarkQ).normalized();
    const Vec3 centre(8.0, 3.0 - 2.0 * i, 2.6);
    pcvpc::sim::SceneObject gate;
    gate.p_w = centre;
    gate.q_w = q_wl;
    gate.gate_inner_m = 1.5;
    gate.gate_outer_m = 1.9;
    scene.push_back(gate);
    pcvpc::sim::SceneObject tag;
    tag.p_w = centre + Vec3(0.0, 0.0, 1.55);
    tag.q_w = q_wl;
    tag.tag_id = i + 1;
    tag.tag_size_m = 0.8;
    scene.push_back(tag);
  }
  return scene;
}

}  // namespace

PCVPC_REGISTER_BENCH(perception_tags,
                     "AprilTag detection + PnP of 1..4 tags in one 640x480 frame (p50_ms, p99_ms "
                     "per tag count)") {
  int views = 40;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--views" && i + 1 < argc) {
      views = std::max(1, std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr, "usage: pcvpc_bench perception_tags [--views N]\n");
      return 2;
    }
  }
  const bool pinned = pcvpc::bench::pinToOneCore();
  pcvpc::sim::SceneRenderer renderer;
  perception::PerceptionParams p;
  p.nthreads = 1;
  p.accepted_ids = {1, 2, 3, 4};
  p.tag_sizes_m = {0.8, 0.8, 0.8, 0.8};
  // Camera poses 6.5–10 m from the row, looking at its middle: every tag of the four-gate row in
  // the image with edges of at least 24 px (views that are not are skipped).
  std::vector<std::pair<Vec3, Quat>> poses;
  std::uint32_t state = 12345;
  const auto uni = [&state] {  // deterministic LCG in [-1, 1)
    state = state * 1664525u + 1013904223u;
    return static_cast<double>(state >> 8) / (1u << 23) - 1.0;
  };
  const std::vector<pcvpc::sim::SceneObject> row4 = gateRow(4);
  while (static_cast<int>(poses.size()) < views) {
    const Vec3 p_wb(0.5 + 1.5 * uni(), 0.8 * uni(), 3.4 + 0.5 * uni());
    const Quat q_wb(Eigen::AngleAxisd(0.12 * uni(), Vec3::UnitZ()) *
                    Eigen::AngleAxisd(-0.05 + 0.08 * uni(), Vec3::UnitY()) *
                    Eigen::AngleAxisd(0.15 * uni(), Vec3::UnitX()));
    Vec3 p_wc;
    Quat q_wc;
    pcvpc::sim::cameraPoseFromBody(p_wb, q_wb, pcvpc::model::CameraMount(), &p_wc, &q_wc);
    bool all = true;
    for (const auto& o : row4) {
      if (o.tag_id < 0) continue;
      std::array<Vec2, 4> c;
      all = all && renderer.tagInView(p_wc, q_wc, o.p_w, o.q_w, o.tag_size_m) &&
            renderer.tagCornersPx(p_wc, q_wc, o.p_w, o.q_w, o.tag_size_m, &c) &&
            perception::testing::minEdgePx(c) >= 24.0;
    }
    if (all) poses.emplace_back(p_wc, q_wc);
  }
  std::printf(
      "perception_tags: 640x480, %d views per tag count, 0.8 m tags at 6.5-10 m, one "
      "core%s\n",
      views, pinned ? " (pinned)" : " (not pinned)");
  pcvpc::bench::JsonLine j;
  j.add("bench", std::string("perception_tags")).add("views", views);
  perception::TagPerception tp(p);
  pcvpc::image_t image;
  for (int pass = 0; pass < 2; ++pass) {  // pass 0 warms up
    for (int n = 1; n <= 4; ++n) {
      const auto scene = gateRow(n);
      pcvpc::bench::Samples ms, cpu_ms;
      int complete = 0, frames = 0;
      for (int rep = 0; rep < 3; ++rep) {
        for (const auto& [p_wc, q_wc] : poses) {
          renderer.render(p_wc, q_wc, scene, &image);
          const perception::ImageFrame view = *perception::frameOf(image);
          const double cpu0 = threadCpuMs();
          pcvpc::bench::Stopwatch sw;
          const perception::TagDetection m = tp.process(view, 0);
          ms.add(sw.elapsedMs());
          cpu_ms.add(threadCpuMs() - cpu0);
          ++frames;
          complete += static_cast<int>(m.tags.size()) == n && m.detected ? 1 : 0;
        }
      }
      if (pass == 0) continue;
      std::printf(
          "  %d tag%s in view: %4d frames, all found in %5.1f %%  p50 %.3f ms  p99 %.3f ms"
          "  max %.3f ms; thread CPU p50 %.3f ms  p99 %.3f ms\n",
          n, n > 1 ? "s" : " ", frames, 100.0 * complete / frames, ms.percentile(50),
          ms.percentile(99), ms.max(), cpu_ms.percentile(50), cpu_ms.percentile(99));
      const std::string k = "tags" + std::to_string(n) + "_";
      j.add(k + "found_pct", 100.0 * complete / frames)
          .add(k + "p50_ms", ms.percentile(50))
          .add(k + "p99_ms", ms.percentile(99))
          .add(k + "cpu_p99_ms", cpu_ms.percentile(99));
    }
  }
  j.add("target_p50_ms", 2.0)
      .add("pinned_one_core", pinned)
      .add("rss_mb", pcvpc::bench::peakRssMb());
  j.print();
  return 0;
}
