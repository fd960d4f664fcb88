// The mission clock starts only when the stack is ready: the estimator has converged and the
// first cold solve succeeded. Judged against the simulator's ground truth, which no flight node
// reads: the true attitude error in the mission's first second stays within the 1σ arming asks
// of the estimate (arming.max_attitude_sigma_deg), far below the error before it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <vector>

#include "pcvpc/control_cmd_t.hpp"
#include "pcvpc/model/quaternion.hpp"
#include "pcvpc/reference_t.hpp"
#include "pcvpc/runner/lockstep.hpp"
#include "pcvpc/runner/trial.hpp"
#include "pcvpc/sim/truth_channel.hpp"
#include "pcvpc/state_estimate_t.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"
#include "pcvpc/truth_t.hpp"

namespace pcvpc::runner {
namespace {

/// Roll and pitch error [deg] of every estimate against the truth at the same time, the time of
/// the mission start (from REFERENCE: utime − mission_time_s) and the CONTROL modes before it.
struct AttitudeRecord {
  std::vector<std::pair<std::int64_t, double>> error_deg;  // (estimate utime, max |roll|,|pitch|)
  std::int64_t mission_start = -1;
  int commands_before_start = 0, idle_before_start = 0;
};

double p99(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::floor(0.99 * static_cast<double>(v.size() - 1)))];
}

AttitudeRecord fly(const std::string& scenario, double seconds) {
  TrialConfig tc;
  tc.mission = loadMission(scenario);
  tc.mission.scenario.duration_s = seconds;
  // Truth on the physics grid, so that every estimate (at an IMU sample time) has its own.
  tc.stack.sim.sensors.truth_hz = static_cast<double>(tc.stack.sim.physics_hz);
  AttitudeRecord rec;
  std::map<std::int64_t, model::Quat> truth;  // truth attitude by utime
  std::vector<std::pair<std::int64_t, model::Quat>> estimates;
  transport::InputCounters c;  // decodeChecked's counts; the flight's own are the nodes'
  tc.observer = [&](const std::string& ch, std::int64_t, const void* d, int n) {
    if (ch == sim::kSimTruth) {
      if (const auto t = transport::decodeChecked<truth_t>(d, n, transport::kNoReceiverClock, &c)) {
        truth[t->utime] = model::fromWxyz(t->q_wb);
      }
    } else if (ch == transport::kStateEstimate) {
      const auto e =
          transport::decodeChecked<state_estimate_t>(d, n, transport::kNoReceiverClock, &c);
      if (e && (e->flags & state_estimate_t::FLAG_NOT_INITIALISED) == 0) {
        estimates.emplace_back(e->utime, model::fromWxyz(e->q_wb));
      }
    } else if (ch == transport::kReference && rec.mission_start < 0) {
      if (const auto r =
              transport::decodeChecked<reference_t>(d, n, transport::kNoReceiverClock, &c)) {
        rec.mission_start = r->utime - std::llround(r->mission_time_s * 1e6);
      }
    } else if (ch == transport::kControl) {
      const auto cmd =
          transport::decodeChecked<control_cmd_t>(d, n, transport::kNoReceiverClock, &c);
      if (cmd && rec.mission_start < 0) {
        ++rec.commands_before_start;
        rec.idle_before_start += cmd->mode == control_cmd_t::MODE_IDLE;
      }
    }
  };
  runTrial(tc);
  for (const auto& [t, q] : estimates) {
    const auto it = truth.find(t);  // truth at the physics times; estimates at IMU sample times
    if (it == truth.end()) continue;
    const model::Vec3 e = model::eulerZyxOf(it->second.conjugate() * q) * 180.0 / M_PI;
    rec.error_deg.emplace_back(t, std::max(std::abs(e.x()), std::abs(e.y())));
  }
  return rec;
}

double armingSigmaBoundDeg() { return controller::ArmingParams().max_attitude_sigma_deg; }

TEST(Arming, TheMissionStartsWithAConvergedAttitudeAndTheAutopilotHoversUntilThen) {
  for (const char* scenario : {"gate_reach_3", "quarter_circle"}) {
    const AttitudeRecord r = fly(scenario, 8.0);
    ASSERT_GT(r.mission_start, 0) << scenario << ": the mission never started";
    ASSERT_GT(r.error_deg.size(), 100u) << scenario;
    const std::int64_t t_first = r.error_deg.front().first;
    std::vector<double> before, first_second, later;
    for (const auto& [t, e] : r.error_deg) {
      if (t < r.mission_start) {
        before.push_back(e);
      } else if (t < r.mission_start + 1000000) {
        first_second.push_back(e);
      } else {
        later.push_back(e);
      }
    }
    ASSERT_FALSE(first_second.empty()) << scenario;
    ASSERT_FALSE(later.empty()) << scenario;
    std::cout << scenario << ": estimator up " << 1e-6 * (r.mission_start - t_first)
              << " s before the mission; attitude error p99 before " << p99(before)
              << "°, first second " << p99(first_second) << "°, later " << p99(later) << "°\n";
    // The autopilot holds its pre-arm hover on its own estimate (not level on the truth), so the
    // vehicle moves a little while the estimator converges; what arming promises still holds.
    const double armed_sigma_deg = armingSigmaBoundDeg();
    EXPECT_LE(p99(first_second), armed_sigma_deg) << scenario;
    EXPECT_LT(p99(first_second), 0.2 * p99(before)) << scenario;
    // Until armed the controller only ever said MODE_IDLE (the autopilot held hover).
    EXPECT_GT(r.commands_before_start, 0) << scenario;
    EXPECT_EQ(r.idle_before_start, r.commands_before_start) << scenario;
  }
}

}  // namespace
}  // namespace pcvpc::runner
