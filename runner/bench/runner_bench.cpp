// pcvpc_bench latency --log FILE: image exposure → CONTROL publish latency, per-channel rates and
//   jitter, from a real-time flight log (log timestamps are receive times at the logger).
// pcvpc_bench lockstep [--speed V] [--seconds S]: simulated seconds per wall second of a
//   quarter-circle flight with rendering, detection, estimation and NMPC on one core.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <map>

#include "pcvpc/runner/log_io.hpp"
#include "pcvpc/runner/trial.hpp"
#include "pcvpc/tools/bench.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"

namespace {
using namespace pcvpc;

const char* argValue(int argc, char** argv, const char* flag, const char* def) {
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], flag) == 0) return argv[i + 1];
  }
  return def;
}
}  // namespace

PCVPC_REGISTER_BENCH(latency, "image-exposure -> CONTROL latency and channel rates from a flight log (--log FILE)") {
  const char* path = argValue(argc, argv, "--log", nullptr);
  if (path == nullptr) {
    std::cerr << "usage: pcvpc_bench latency --log FILE" << std::endl;
    return 2;
  }
  std::map<std::string, std::vector<std::int64_t>> times;
  struct Tag {
    std::int64_t exposure, processed, t;
  };
  struct Est {
    std::int64_t utime, image_utime, t;
  };
  struct Ctl {
    std::int64_t estimate_utime, t;
    int mode;
  };
  std::vector<Tag> tags;
  std::vector<Est> ests;
  std::vector<Ctl> ctls;
  std::map<std::int64_t, std::int64_t> camera_t;  // exposure -> logger receive time
  transport::InputCounters c;
  runner::readLog(path, [&](const std::string& ch, std::int64_t t, const void* d, int n) {
    times[ch].push_back(t);
    if (ch == transport::kCamera) {
      if (auto m = transport::decodeChecked<image_t>(d, n, &c)) camera_t[m->utime] = t;
    } else if (ch == transport::kTag) {
      if (auto m = transport::decodeChecked<tag_detection_t>(d, n, &c); m && m->detected) {
        tags.push_back({m->utime, m->processed_utime, t});
      }
    } else if (ch == transport::kStateEstimate) {
      if (auto m = transport::decodeChecked<state_estimate_t>(d, n, &c); m && m->feature_valid) {
        // feature_age_s is measured against the estimator's clock at publication (≈ receive time t).
        ests.push_back({m->utime, t - static_cast<std::int64_t>(std::llround(m->feature_age_s * 1e6)), t});
      }
    } else if (ch == transport::kControl) {
      if (auto m = transport::decodeChecked<control_cmd_t>(d, n, &c)) ctls.push_back({m->estimate_utime, t, m->mode});
    }
  });
  // For each detection: the first estimate (after the detection arrived) whose fused image is this
  // one or newer, then the first fresh-plan CONTROL solved from that estimate or a later one.
  // Stages (all from exposure, ms): CAMERA at the logger, TAG ready in perception (its own stamp),
  // TAG at the logger, fused estimate at the logger, CONTROL at the logger.
  tools::Samples lat_ms, camera_ms, ready_ms, tag_ms, est_ms;
  std::size_t ei = 0, ci = 0;
  for (const auto& tg : tags) {
    while (ei < ests.size() && (ests[ei].t < tg.t || ests[ei].image_utime < tg.exposure - 500)) ++ei;
    if (ei >= ests.size()) break;
    while (ci < ctls.size() && (ctls[ci].t < ests[ei].t || ctls[ci].estimate_utime < ests[ei].utime ||
                                ctls[ci].mode != control_cmd_t::MODE_MPC)) {
      ++ci;
    }
    if (ci >= ctls.size()) break;
    lat_ms.add(1e-3 * static_cast<double>(ctls[ci].t - tg.exposure));
    if (auto it = camera_t.find(tg.exposure); it != camera_t.end()) {
      camera_ms.add(1e-3 * static_cast<double>(it->second - tg.exposure));
    }
    ready_ms.add(1e-3 * static_cast<double>(tg.processed - tg.exposure));
    tag_ms.add(1e-3 * static_cast<double>(tg.t - tg.exposure));
    est_ms.add(1e-3 * static_cast<double>(ests[ei].t - tg.exposure));
    if (std::getenv("PCVPC_LATENCY_TRACE") != nullptr) {
      std::cout << "exposure " << tg.exposure << " tag +" << 1e-3 * (tg.t - tg.exposure) << " ms, estimate +"
                << 1e-3 * (ests[ei].t - tg.exposure) << " ms, control +" << 1e-3 * (ctls[ci].t - tg.exposure)
                << " ms\n";
    }
  }
  const auto stage = [](const char* name, const tools::Samples& s) {
    std::cout << "stage exposure -> " << name << ": p50 " << s.percentile(50) << " ms, p90 " << s.percentile(90)
              << " ms, p99 " << s.percentile(99) << " ms, max " << s.max() << " ms (" << s.size() << ")\n";
  };
  stage("CAMERA received (logger)", camera_ms);
  stage("TAG ready (perception)", ready_ms);
  stage("TAG received (logger)", tag_ms);
  stage("fused STATE_ESTIMATE received (logger)", est_ms);
  stage("CONTROL received (logger)", lat_ms);
  tools::JsonLine j;
  j.add("bench", std::string("latency"));
  j.add("detections", static_cast<std::int64_t>(tags.size())).add("samples", static_cast<std::int64_t>(lat_ms.size()));
  j.add("latency_p50_ms", lat_ms.percentile(50)).add("latency_p90_ms", lat_ms.percentile(90));
  j.add("latency_p99_ms", lat_ms.percentile(99)).add("latency_max_ms", lat_ms.max());
  j.add("camera_p99_ms", camera_ms.percentile(99)).add("tag_ready_p99_ms", ready_ms.percentile(99));
  j.add("tag_p99_ms", tag_ms.percentile(99)).add("estimate_p99_ms", est_ms.percentile(99));
  for (const auto& kv : times) {
    const auto& v = kv.second;
    if (v.size() < 3) continue;
    tools::Samples dt;
    for (std::size_t i = 1; i < v.size(); ++i) dt.add(1e-3 * static_cast<double>(v[i] - v[i - 1]));
    const double span_s = 1e-6 * static_cast<double>(v.back() - v.front());
    const double rate = (v.size() - 1) / span_s;
    double var = 0;
    const double mean = dt.mean();
    for (double x : dt.values()) var += (x - mean) * (x - mean);
    const double jitter = std::sqrt(var / dt.size());
    std::cout << kv.first << ": " << rate << " Hz, period p50 " << dt.percentile(50) << " ms, jitter (std) " << jitter
              << " ms, max gap " << dt.max() << " ms\n";
    j.add("rate_hz_" + kv.first, rate).add("jitter_ms_" + kv.first, jitter);
  }
  j.print();
  return 0;
}

PCVPC_REGISTER_BENCH(lockstep, "lockstep throughput: quarter circle with camera + detection on one core (--speed V)") {
  tools::pinToOneCore(0);
  const double speed = std::atof(argValue(argc, argv, "--speed", "8"));
  runner::TrialConfig tc;
  tc.mission = runner::makeMission("quarter_circle", speed, 1, tc.stack.controller.camera_mount);
  tc.stack.perception.nthreads = 1;
  const auto r = runner::runTrial(tc);
  std::cout << "flight: " << r.summary.toJson() << "\n";
  tools::JsonLine j;
  j.add("bench", std::string("lockstep")).add("speed_mps", speed).add("sim_s", r.sim_time_s).add("wall_s", r.wall_time_s);
  j.add("realtime_factor", r.sim_time_s / r.wall_time_s).add("solves", r.controller_solves);
  j.add("solve_p50_ms", r.summary.solve_p50_ms).add("success", r.summary.success);
  j.print();
  return 0;
}
