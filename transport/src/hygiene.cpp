#include "pcvpc/transport/hygiene.hpp"

#include <cmath>
#include <cstdlib>

#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/node_clock.hpp"

namespace pcvpc::transport {
namespace {

bool fin(double v) { return std::isfinite(v); }
template <std::size_t N>
bool fin(const double (&a)[N]) {
  for (double v : a) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}
template <std::size_t N, std::size_t M>
bool fin(const double (&a)[N][M]) {
  for (const auto& row : a) {
    if (!fin(row)) return false;
  }
  return true;
}
template <class Row>
bool finRows(const std::vector<Row>& rows) {
  for (const auto& r : rows) {
    if (!fin(r)) return false;
  }
  return true;
}
template <std::size_t M>
bool finRows(const std::vector<std::vector<double>>& rows) {
  for (const auto& r : rows) {
    if (r.size() != M) return false;
    for (double v : r) {
      if (!std::isfinite(v)) return false;
    }
  }
  return true;
}
bool finVec(const std::vector<double>& v) {
  for (double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

}  // namespace

std::string resolveLcmUrl(const std::string& flag_value) {
  if (!flag_value.empty()) return flag_value;
  const char* env = std::getenv("LCM_DEFAULT_URL");
  if (env != nullptr && env[0] != '\0') return env;
  return kDefaultLcmUrl;
}

bool allFinite(const imu_t& m) { return fin(m.gyro) && fin(m.accel); }
bool allFinite(const velocity_t& m) { return fin(m.v_body) && fin(m.sigma); }
bool allFinite(const heading_t& m) { return fin(m.yaw) && fin(m.sigma); }
bool allFinite(const image_t& m) {
  return fin(m.fx) && fin(m.fy) && fin(m.cx) && fin(m.cy) && fin(m.distortion) &&
         fin(m.distortion_ext) &&
         static_cast<std::size_t>(m.size) == m.data.size();
}
bool allFinite(const detected_tag_t& m) {
  return fin(m.corners_px) && fin(m.center_px) && fin(m.q_cl) && fin(m.bearing) &&
         fin(m.distance) && fin(m.p_c) && fin(m.q_ct) && fin(m.reprojection_error_px) &&
         fin(m.decision_margin);
}
bool allFinite(const tag_detection_t& m) {
  // Geometry fields of a non-detection are don't-care but must still be numbers.
  if (!(fin(m.corners_px) && fin(m.center_px) && fin(m.q_cl) && fin(m.bearing) && fin(m.distance) &&
        fin(m.p_c) && fin(m.q_ct) && fin(m.reprojection_error_px) && fin(m.decision_margin)))
    return false;
  // A message built in code (not decoded) can disagree with its own count.
  if (m.num_tags < 0 || static_cast<std::size_t>(m.num_tags) != m.tags.size()) return false;
  for (const detected_tag_t& t : m.tags) {
    if (!allFinite(t)) return false;
  }
  return true;
}
bool allFinite(const state_estimate_t& m) {
  return fin(m.v_w) && fin(m.q_wb) && fin(m.omega_b) && fin(m.q_cl) && fin(m.distance) &&
         fin(m.feature_age_s) && fin(m.gyro_bias) && fin(m.accel_bias) && fin(m.sigma_v_w) &&
         fin(m.sigma_att) && fin(m.sigma_bearing) && fin(m.sigma_distance) && fin(m.q_ct) &&
         fin(m.sigma_q_ct);
}
bool allFinite(const control_cmd_t& m) { return fin(m.thrust) && fin(m.omega_b); }
bool allFinite(const mpc_plan_t& m) {
  return fin(m.dt) && finRows<12>(m.x) && finRows<4>(m.u) && finRows<2>(m.s_pred) &&
         fin(m.cost_total) && fin(m.cost_visual) && fin(m.cost_perception) && fin(m.cost_action) &&
         fin(m.cost_input) && fin(m.solve_ms) && fin(m.min_image_margin) && fin(m.prepare_ms);
}
bool allFinite(const reference_t& m) {
  return fin(m.dt) && fin(m.mission_time_s) && finRows<2>(m.s_star) && finVec(m.d_star) &&
         finRows<3>(m.v_star) && finRows<4>(m.q_star) && fin(m.thrust_excess_m_s2);
}
bool allFinite(const truth_t& m) {
  return fin(m.p_w) && fin(m.v_w) && fin(m.q_wb) && fin(m.omega_b) && fin(m.landmark_p_w) &&
         fin(m.landmark_q_wl) && fin(m.q_cl) && fin(m.s_true) && fin(m.d_true) &&
         fin(m.motor_thrust_n);
}
bool allFinite(const sim_status_t& m) { return fin(m.progress); }
bool allFinite(const node_health_t& m) { return fin(m.prepare_ms_last) && fin(m.prepare_ms_max); }
bool allFinite(const autopilot_status_t& m) {
  return fin(m.battery_scale) && fin(m.battery_v) && fin(m.timesync_uncertainty_s) &&
         fin(m.timesync_rtt_s);
}

InputCounters& InputCounters::operator+=(const InputCounters& o) {
  received += o.received;
  dropped_decode += o.dropped_decode;
  dropped_nonfinite += o.dropped_nonfinite;
  dropped_order += o.dropped_order;
  dropped_invalid += o.dropped_invalid;
  dropped_length += o.dropped_length;
  dropped_size += o.dropped_size;
  dropped_clock += o.dropped_clock;
  dropped_foreign += o.dropped_foreign;
  decoder_threw += o.decoder_threw;
  return *this;
}

bool outsideSkew(std::int64_t utime, std::int64_t now_utime) {
  const std::int64_t d = subSaturating(utime, now_utime);
  return d > kMaxClockSkewUs || d < -kMaxClockSkewUs;
}

namespace {
template <class Msg>
std::optional<MessageStamp> stampOf(const void* data, int size) {
  InputCounters scratch;
  const std::optional<Msg> m = decodeChecked<Msg>(data, size, kNoReceiverClock, &scratch);
  if (!m) return std::nullopt;
  return MessageStamp{m->utime, m->flight_id};
}
}  // namespace

std::optional<MessageStamp> checkedStamp(const std::string& channel, const void* data, int size) {
  if (channel == kImu) return stampOf<imu_t>(data, size);
  if (channel == kVelocity) return stampOf<velocity_t>(data, size);
  if (channel == kHeading) return stampOf<heading_t>(data, size);
  if (channel == kCamera) return stampOf<image_t>(data, size);
  if (channel == kTag) return stampOf<tag_detection_t>(data, size);
  if (channel == kStateEstimate) return stampOf<state_estimate_t>(data, size);
  if (channel == kControl) return stampOf<control_cmd_t>(data, size);
  if (channel == kMpcPlan) return stampOf<mpc_plan_t>(data, size);
  if (channel == kReference) return stampOf<reference_t>(data, size);
  if (channel == kSimStatus) return stampOf<sim_status_t>(data, size);
  if (channel == kNodeHealth) return stampOf<node_health_t>(data, size);
  return std::nullopt;
}

void countWireError(WireError e, InputCounters* counters) {
  switch (e) {
    case WireError::kNone:
      return;
    case WireError::kDecode:
      ++counters->dropped_decode;
      return;
    case WireError::kLength:
      ++counters->dropped_length;
      return;
    case WireError::kSize:
      ++counters->dropped_size;
      return;
  }
}

node_health_t makeHealth(std::int64_t utime, const std::string& node, const InputCounters& c,
                         std::int64_t handler_errors) {
  node_health_t h{};  // every field this does not set is zero
  h.utime = utime;
  h.node = node;
  h.received = c.received;
  h.dropped_decode = c.dropped_decode;
  h.dropped_nonfinite = c.dropped_nonfinite;
  h.dropped_order = c.dropped_order;
  h.dropped_invalid = c.dropped_invalid;
  h.dropped_length = c.dropped_length;
  h.dropped_size = c.dropped_size;
  h.dropped_clock = c.dropped_clock;
  h.dropped_foreign = c.dropped_foreign;
  h.handler_errors = handler_errors + c.decoder_threw;
  h.failsafe_entries = 0;  // nodes with a failsafe fill these (Node::health)
  h.failsafe_exits = 0;
  h.failsafe_cause = node_health_t::FAILSAFE_NONE;
  h.penalty_plans = 0;  // the controller fills these
  h.shifted_plans = 0;
  h.preparations = 0;
  h.discarded_preparations = 0;
  h.prepare_ms_last = 0.0;
  h.prepare_ms_max = 0.0;
  return h;
}

}  // namespace pcvpc::transport
