#pragma once
// Hand-made message streams for the evaluator's tests: encoded messages fed as a flight's bus
// would carry them, independent of the flight stack.
#include <cstdint>
#include <string>
#include <vector>

#include "pcvpc/evaluation/evaluator.hpp"
#include "pcvpc/reference_t.hpp"
#include "pcvpc/tag_detection_t.hpp"
#include "pcvpc/truth_t.hpp"

namespace pcvpc::evaluation {

template <class Msg>
void feed(FlightEvaluator& e, const std::string& ch, const Msg& m) {
  std::vector<std::uint8_t> b(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  e.observe(ch, m.utime, b.data(), static_cast<int>(b.size()));
}

/// A truth sample: level, heading +x_W, the landmark straight ahead in view 2 m away.
inline truth_t truthAt(std::int64_t utime, const model::Vec3& p, const model::Vec3& v) {
  truth_t t{};
  t.utime = utime;
  for (int i = 0; i < 3; ++i) {
    t.p_w[i] = p[i];
    t.v_w[i] = v[i];
  }
  t.q_wb[0] = 1;
  t.landmark_q_wl[0] = 1;
  t.q_cl[0] = 1;
  t.d_true = 2;
  t.tag_in_view = true;
  return t;
}

inline tag_detection_t tagAt(std::int64_t utime, bool detected) {
  tag_detection_t m{};
  m.utime = utime;
  m.detected = detected;
  m.bearing[2] = 1;
  m.q_cl[0] = 1;
  m.q_ct[0] = 1;
  m.distance = 2;
  m.reason = detected ? "" : "no_tag";
  return m;
}

/// A REFERENCE whose node 0 is at utime, mission time 0 (a one-interval horizon, the smallest
/// plausible one).
inline reference_t referenceAt(std::int64_t utime) {
  reference_t m{};
  m.utime = utime;
  m.num_nodes = 2;
  m.dt = 0.05;
  m.mission_time_s = 0;
  m.s_star.assign(2, std::vector<double>(2, 0.0));
  m.d_star.assign(2, 2.0);
  m.v_star.assign(2, std::vector<double>(3, 0.0));
  m.q_star.assign(2, std::vector<double>{1, 0, 0, 0});
  return m;
}

}  // namespace pcvpc::evaluation
