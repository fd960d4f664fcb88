// pcvpc_bench render [--frames N] [--noise SIGMA_DN] [--blur SIGMA_PX] [--distortion]:
// time to render one 640x480 frame with the default scene, from poses sweeping 1.5–14 m and the
// field of view (the mix a gate-reaching run sees).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "pcvpc/bench/bench.hpp"
#include "pcvpc/sim/renderer.hpp"

PCVPC_REGISTER_BENCH(render, "rendering one 640x480 CAMERA frame (p50_ms, p99_ms)") {
  int frames = 400;
  pcvpc::sim::RenderParams params;
  pcvpc::model::CameraIntrinsics k;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--frames" && i + 1 < argc)
      frames = std::atoi(argv[++i]);
    else if (a == "--noise" && i + 1 < argc)
      params.noise_sigma_dn = std::atof(argv[++i]);
    else if (a == "--blur" && i + 1 < argc)
      params.blur_sigma_px = std::atof(argv[++i]);
    else if (a == "--distortion")
      k.distortion = {-0.28, 0.09, 0.0008, -0.0006, -0.012};
    else {
      std::fprintf(
          stderr,
          "usage: pcvpc_bench render [--frames N] [--noise DN] [--blur PX] [--distortion]\n");
      return 2;
    }
  }
  const bool pinned = pcvpc::bench::pinToOneCore();
  pcvpc::sim::SceneRenderer renderer(k, params);
  const Eigen::Vector3d p_wl(6.0, 0.0, 3.0);
  const Eigen::Quaterniond q_wl(0.5, -0.5, 0.5, -0.5);
  pcvpc::image_t img;
  pcvpc::bench::Samples ms;
  for (int f = -20; f < frames; ++f) {  // 20 warm-up frames
    const double phase = 2.0 * M_PI * (f < 0 ? 0 : f) / frames;
    const double d = 1.5 + 12.5 * (0.5 - 0.5 * std::cos(phase));  // 1.5 .. 14 m
    const Eigen::Vector3d p_wb =
        p_wl + Eigen::Vector3d(-d, 0.3 * d * std::sin(3 * phase), 0.1 * d * std::cos(5 * phase));
    const double yaw =
        std::atan2(p_wl.y() - p_wb.y(), p_wl.x() - p_wb.x()) + 0.3 * std::sin(7 * phase);
    const Eigen::Quaterniond q_wb =
        Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
        Eigen::AngleAxisd(0.2 * std::sin(2 * phase), Eigen::Vector3d::UnitY()) *
        Eigen::AngleAxisd(0.2 * std::cos(3 * phase), Eigen::Vector3d::UnitX());
    Eigen::Vector3d p_wc;
    Eigen::Quaterniond q_wc;
    pcvpc::sim::cameraPoseFromBody(p_wb, q_wb, pcvpc::model::CameraMount(), &p_wc, &q_wc);
    pcvpc::sim::RenderOptions o;
    o.noise_seed = static_cast<std::uint64_t>(f + 100);
    pcvpc::bench::Stopwatch sw;
    renderer.render(p_wc, q_wc, p_wl, q_wl, &img, o);
    const double t = sw.elapsedMs();
    if (f >= 0) ms.add(t);
  }
  std::printf("render %dx%d, %d frames, noise %.1f DN, blur %.1f px, distortion %s\n", k.width_px,
              k.height_px, frames, params.noise_sigma_dn, params.blur_sigma_px,
              k.distortion[0] != 0.0 ? "on" : "off");
  std::printf("p50 %.3f ms  p90 %.3f ms  p99 %.3f ms  max %.3f ms\n", ms.percentile(50),
              ms.percentile(90), ms.percentile(99), ms.max());
  pcvpc::bench::JsonLine j;
  j.add("bench", std::string("render"))
      .add("width", k.width_px)
      .add("height", k.height_px)
      .add("frames", frames)
      .add("p50_ms", ms.percentile(50))
      .add("p90_ms", ms.percentile(90))
      .add("p99_ms", ms.percentile(99))
      .add("max_ms", ms.max())
      .add("target_p50_ms", 2.0)
      .add("pinned_one_core", pinned)
      .add("peak_rss_mb", pcvpc::bench::peakRssMb());
  j.print();
  return 0;
}
