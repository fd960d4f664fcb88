#include "pcvpc/evaluation/gate_crossing.hpp"

#include <algorithm>
#include <cmath>

namespace pcvpc::evaluation {

std::vector<GateCrossing> gateCrossings(const std::vector<TrackSample>& track,
                                        const std::vector<GateGeometry>& gates) {
  std::vector<GateCrossing> out;
  if (gates.empty() || track.size() < 2) return out;
  std::size_t target = 0;
  // Position of sample i in the target gate's frame L.
  auto inGate = [&](std::size_t i) {
    const GateGeometry& g = gates[target];
    return model::Vec3(g.q_wl.conjugate() * (track[i].p_w - g.p_w));
  };
  model::Vec3 prev = inGate(0);
  for (std::size_t i = 1; i < track.size() && target < gates.size(); ++i) {
    const model::Vec3 cur = inGate(i);
    if (prev.z() < 0.0 && cur.z() >= 0.0) {
      const double f = -prev.z() / (cur.z() - prev.z());
      const model::Vec3 at = prev + f * (cur - prev);
      const GateGeometry& g = gates[target];
      if (std::abs(at.x()) <= g.capture_m && std::abs(at.y()) <= g.capture_m) {
        GateCrossing c;
        c.t_s = track[i - 1].t_s + f * (track[i].t_s - track[i - 1].t_s);
        c.at_l = at.head<2>();
        c.margin_m = 0.5 * g.inner_m - std::max(std::abs(at.x()), std::abs(at.y()));
        c.inside = c.margin_m >= 0.0;
        out.push_back(c);
        if (++target == gates.size()) break;
        prev = inGate(i);  // the next gate's frame
        continue;
      }
    }
    prev = cur;
  }
  return out;
}

bool courseFlown(const std::vector<GateCrossing>& crossings, std::size_t num_gates) {
  return num_gates > 0 && crossings.size() == num_gates &&
         std::all_of(crossings.begin(), crossings.end(),
                     [](const GateCrossing& c) { return c.inside; });
}

}  // namespace pcvpc::evaluation
