#pragma once
// Shared helpers of the simulator tests.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pcvpc/control_cmd_t.hpp"
#include "pcvpc/sim/simulator.hpp"
#include "pcvpc/transport/publisher.hpp"

namespace pcvpc::sim::test {

constexpr std::int64_t kStart = 1'700'000'000'000'000;  // an arbitrary CLOCK_REALTIME-like origin

inline SimParams quietParams() {
  SimParams p;
  p.sensors.noise_enabled = false;
  return p;
}

inline Scenario hoverScenario(double duration_s = 30.0) {
  Scenario s = loadScenario("gate_reach_3");
  s.duration_s = duration_s;
  return s;
}

inline control_cmd_t command(std::int64_t utime, double thrust, const Vec3& omega,
                             std::int8_t mode = control_cmd_t::MODE_MPC,
                             std::int8_t phase = control_cmd_t::PHASE_NONE) {
  control_cmd_t c{};
  c.utime = utime;
  c.flight_id = 0;
  c.estimate_utime = utime;
  c.thrust = thrust;
  for (int i = 0; i < 3; ++i) c.omega_b[i] = omega[i];
  c.mode = mode;
  c.failsafe_phase = phase;
  return c;
}

/// Decodes every record of `channel`.
template <class Msg>
std::vector<Msg> decodeAll(const transport::RecordingPublisher& rec, const std::string& channel) {
  std::vector<Msg> out;
  for (const auto& r : rec.records) {
    if (r.channel != channel) continue;
    Msg m;
    m.decode(r.data.data(), 0, static_cast<int>(r.data.size()));
    out.push_back(m);
  }
  return out;
}

/// Advances in steps of `step_us`, calling `each(t)` before every step (send commands there).
inline void run(Simulator& sim, double seconds, transport::Publisher& out,
                const std::function<void(std::int64_t)>& each = nullptr,
                std::int64_t step_us = 1000) {
  const std::int64_t end = sim.nowUtime() + static_cast<std::int64_t>(seconds * 1e6);
  for (std::int64_t t = sim.nowUtime() + step_us; t <= end; t += step_us) {
    if (each) each(t - step_us);
    sim.advanceTo(t, out);
  }
}

}  // namespace pcvpc::sim::test
