#include "pcvpc/runner/control_compare.hpp"

#include <algorithm>
#include <cmath>

#include "pcvpc/runner/log_io.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"

namespace pcvpc::runner {
namespace {

/// Each estimate's first command (the one published at its solve), by estimate_utime.
std::map<std::int64_t, control_cmd_t> firstPerEstimate(const std::vector<control_cmd_t>& s) {
  std::map<std::int64_t, control_cmd_t> out;
  for (const control_cmd_t& c : s) {
    if (c.estimate_utime != 0) out.emplace(c.estimate_utime, c);  // keeps the first
  }
  return out;
}

}  // namespace

double ControlComparison::matchPercent() const {
  return paired > 0 ? 100.0 * static_cast<double>(matched) / static_cast<double>(paired) : 0.0;
}

double ControlComparison::pairedPercent() const {
  return estimates_a > 0 ? 100.0 * static_cast<double>(paired) / static_cast<double>(estimates_a)
                         : 0.0;
}

ControlComparison compareControls(const std::vector<control_cmd_t>& a,
                                  const std::vector<control_cmd_t>& b,
                                  const ControlTolerance& tol) {
  const auto first_a = firstPerEstimate(a);
  const auto first_b = firstPerEstimate(b);
  ControlComparison r;
  r.estimates_a = static_cast<std::int64_t>(first_a.size());
  r.estimates_b = static_cast<std::int64_t>(first_b.size());
  for (const auto& [utime, ca] : first_a) {
    const auto it = first_b.find(utime);
    if (it == first_b.end()) continue;
    const control_cmd_t& cb = it->second;
    ++r.paired;
    ++r.paired_by_mode[ca.mode];
    ControlMismatch d;
    d.estimate_utime = utime;
    d.mode_a = ca.mode;
    d.mode_b = cb.mode;
    d.thrust_diff_m_s2 = cb.thrust - ca.thrust;
    for (int i = 0; i < 3; ++i) {
      d.rate_diff_rad_s = std::max(d.rate_diff_rad_s, std::abs(cb.omega_b[i] - ca.omega_b[i]));
    }
    const bool same_mode = ca.mode == cb.mode;
    if (same_mode) {
      r.max_thrust_diff_m_s2 = std::max(r.max_thrust_diff_m_s2, std::abs(d.thrust_diff_m_s2));
      r.max_rate_diff_rad_s = std::max(r.max_rate_diff_rad_s, d.rate_diff_rad_s);
    } else {
      ++r.mode_mismatches;
    }
    // Written so that a NaN difference is a mismatch.
    const bool close =
        std::abs(d.thrust_diff_m_s2) <= tol.thrust_m_s2 && d.rate_diff_rad_s <= tol.rate_rad_s;
    if (same_mode && close) {
      ++r.matched;
    } else {
      r.mismatches.push_back(d);
    }
  }
  return r;
}

std::vector<control_cmd_t> readControls(const std::string& log_path, std::int64_t* undecodable) {
  std::vector<control_cmd_t> out;
  transport::InputCounters c;
  const std::int64_t flight = logFlightId(log_path);  // the log's flight only
  readLog(log_path, [&](const std::string& ch, std::int64_t, const void* d, int n) {
    if (ch != transport::kControl || !ofFlight(d, n, flight)) return;
    // Any time stamp: a log recorded from a replay holds old utimes at new event times.
    if (auto m = transport::decodeChecked<control_cmd_t>(d, n, transport::kNoReceiverClock, &c)) {
      out.push_back(*m);
    }
  });
  if (undecodable != nullptr) *undecodable = c.dropped();
  return out;
}

std::string controlModeName(int mode) {
  switch (mode) {
    case control_cmd_t::MODE_MPC:
      return "MPC";
    case control_cmd_t::MODE_PLAN_HOLD:
      return "PLAN_HOLD";
    case control_cmd_t::MODE_FAILSAFE:
      return "FAILSAFE";
    case control_cmd_t::MODE_IDLE:
      return "IDLE";
    default:
      return std::to_string(mode);
  }
}

}  // namespace pcvpc::runner
