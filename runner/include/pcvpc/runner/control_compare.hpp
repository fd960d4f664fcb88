#pragma once
/// @file
/// Compares two CONTROL streams command by command: a recorded flight's and that of a replay of
/// its sensor channels into live nodes (lcm-logplayer into nodes run with --clock message), or of
/// the same replay with a changed controller config. Commands pair by `estimate_utime`, the
/// state estimate their plan was solved from: each stream's first command for an estimate (the
/// one published at the solve; later ones play the same plan) against the other's. A pair
/// matches when the modes agree and thrust and body rates are within the tolerances.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "pcvpc/control_cmd_t.hpp"

namespace pcvpc::runner {

/// What counts as the same command.
struct ControlTolerance {
  double thrust_m_s2 = 0.3;  ///< |Δ thrust| at most [m/s^2]
  double rate_rad_s = 0.05;  ///< |Δ ω_b| per axis at most [rad/s]
};

/// One paired command whose mode, thrust or rates differ (for the listing of mismatches).
struct ControlMismatch {
  std::int64_t estimate_utime = 0;
  int mode_a = 0, mode_b = 0;
  double thrust_diff_m_s2 = 0.0;  ///< b − a [m/s^2]
  double rate_diff_rad_s = 0.0;   ///< max over axes of |b − a| [rad/s]
};

struct ControlComparison {
  std::int64_t estimates_a = 0;  ///< distinct estimate_utime values with a command in stream a
  std::int64_t estimates_b = 0;
  std::int64_t paired = 0;   ///< estimates with a command in both streams
  std::int64_t matched = 0;  ///< pairs with the same mode, thrust and rates within tolerance
  std::int64_t mode_mismatches = 0;
  std::map<int, std::int64_t> paired_by_mode;  ///< pairs by stream a's mode
  double max_thrust_diff_m_s2 = 0.0;           ///< over the pairs with the same mode
  double max_rate_diff_rad_s = 0.0;
  std::vector<ControlMismatch> mismatches;  ///< every pair that did not match, by estimate_utime
  /// matched / paired [%]; 0 without pairs.
  double matchPercent() const;
  /// paired / estimates_a [%]: how much of stream a the comparison covers; 0 when a is empty.
  double pairedPercent() const;
};

/// Pairs a and b (in their order of arrival) by estimate_utime and judges each pair. Commands
/// with estimate_utime 0 (no estimate yet) are left out.
ControlComparison compareControls(const std::vector<control_cmd_t>& a,
                                  const std::vector<control_cmd_t>& b,
                                  const ControlTolerance& tol = {});

/// The CONTROL messages of an LCM log, in file order; what does not decode is counted in
/// `*undecodable` (may be null) and left out. Throws std::runtime_error when the file cannot be
/// opened.
std::vector<control_cmd_t> readControls(const std::string& log_path,
                                        std::int64_t* undecodable = nullptr);

/// The name of a control_cmd_t mode ("MPC", "PLAN_HOLD", "FAILSAFE", "IDLE", else the number).
std::string controlModeName(int mode);

}  // namespace pcvpc::runner
