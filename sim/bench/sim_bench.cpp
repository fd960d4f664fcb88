// pcvpc_bench sim [--seconds S] [--camera]: physics (1 kHz RK4 + rate loop) and all sensor streams
// (IMU, VELOCITY, HEADING, SIM_TRUTH, SIM_STATUS, NODE_HEALTH, encoded) without rendering, on one
// core, with CONTROL commands at 20 Hz; prints the real-time factor. --camera adds the 30 Hz
// frames.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "pcvpc/bench/bench.hpp"
#include "pcvpc/sim/simulator.hpp"

namespace {
class CountingPublisher : public pcvpc::transport::Publisher {
 public:
  void publishRaw(const std::string&, const void*, int size) override {
    ++messages;
    bytes += size;
  }
  std::int64_t messages = 0, bytes = 0;
};
}  // namespace

PCVPC_REGISTER_BENCH(sim, "simulator physics + sensors without rendering (realtime_factor)") {
  double seconds = 120.0;
  bool camera = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seconds" && i + 1 < argc) {
      seconds = std::atof(argv[++i]);
    } else if (a == "--camera") {
      camera = true;
    } else {
      std::fprintf(stderr, "usage: pcvpc_bench sim [--seconds S] [--camera]\n");
      return 2;
    }
  }
  const bool pinned = pcvpc::bench::pinToOneCore();
  pcvpc::sim::SimParams params;  // defaults: noise on, 1 kHz physics
  pcvpc::sim::Scenario sc = pcvpc::sim::loadScenario("gate_reach_2");
  sc.duration_s = seconds + 1.0;
  const std::int64_t start = 1'700'000'000'000'000;
  pcvpc::sim::Simulator sim(params, sc, start);
  sim.setCameraEnabled(camera);
  CountingPublisher out;
  pcvpc::bench::Samples chunk_us;  // wall time per 50 ms of simulated time
  pcvpc::bench::Stopwatch total;
  std::int64_t cmd_utime = start;
  const int chunks = static_cast<int>(seconds * 20.0);
  for (int k = 0; k < chunks; ++k) {
    // A 20 Hz command stream (as the controller's plan playback): weaving rates around a level,
    // altitude-holding attitude (a crude closed loop on the true state keeps the run airborne).
    const double t = 0.05 * k;
    const auto& st = sim.state();
    const Eigen::Quaterniond level(
        Eigen::AngleAxisd(pcvpc::model::yawOf(st.q_wb), Eigen::Vector3d::UnitZ()));
    const Eigen::Vector3d e = 3.0 * pcvpc::model::quatErrorVector(level, st.q_wb);
    const double tilt_cos = std::max(0.5, (st.q_wb * Eigen::Vector3d::UnitZ()).z());
    pcvpc::control_cmd_t c{};
    c.utime = cmd_utime += 50000;
    c.estimate_utime = c.utime;
    c.thrust = (9.81 + 2.0 * (3.0 - st.p_w.z()) - 2.0 * st.v_w.z()) / tilt_cos;
    c.omega_b[0] = e.x() + 0.3 * std::sin(1.3 * t);
    c.omega_b[1] = e.y() + 0.3 * std::cos(0.9 * t);
    c.omega_b[2] = 0.2 * std::sin(0.5 * t);
    c.mode = pcvpc::control_cmd_t::MODE_MPC;
    sim.applyControl(c, sim.nowUtime());
    pcvpc::bench::Stopwatch sw;
    sim.advanceTo(start + (k + 1) * 50000, out);
    chunk_us.add(sw.elapsedUs());
  }
  const double wall_s = total.elapsedMs() / 1e3;
  const double sim_s = (sim.nowUtime() - start) / 1e6;
  const double rtf = sim_s / wall_s;
  std::printf(
      "simulated %.1f s in %.3f s wall (%s): real-time factor %.0f, %lld messages, %.1f MB\n",
      sim_s, wall_s, camera ? "with camera" : "no camera", rtf,
      static_cast<long long>(out.messages), out.bytes / 1e6);
  std::printf("per 50 ms of sim time: p50 %.1f us, p99 %.1f us, max %.1f us; state %s\n",
              chunk_us.percentile(50), chunk_us.percentile(99), chunk_us.max(),
              sim.status().state == pcvpc::sim_status_t::STATE_RUNNING
                  ? "running"
                  : sim.status().reason.c_str());
  pcvpc::bench::JsonLine j;
  j.add("bench", std::string("sim"))
      .add("camera", camera)
      .add("physics_hz", params.physics_hz)
      .add("sim_seconds", sim_s)
      .add("wall_seconds", wall_s)
      .add("realtime_factor", rtf)
      .add("target_realtime_factor", 200.0)
      .add("chunk50ms_p50_us", chunk_us.percentile(50))
      .add("chunk50ms_p99_us", chunk_us.percentile(99))
      .add("messages", out.messages)
      .add("pinned_one_core", pinned)
      .add("peak_rss_mb", pcvpc::bench::peakRssMb());
  j.print();
  return 0;
}
