// The CONTROL-stream comparison of the tuning loop (pcvpc_control_compare) and the log clock that
// lets the log readers take a log recorded during a replay into nodes on the message clock.
// Streams are built here by hand, so every count and difference has a known answer.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <vector>

#include "pcvpc/runner/control_compare.hpp"
#include "pcvpc/runner/log_io.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/publisher.hpp"

namespace pcvpc::runner {
namespace {

control_cmd_t cmd(std::int64_t estimate_utime, double thrust, double wx, int mode) {
  control_cmd_t c{};
  c.utime = estimate_utime + 1000;
  c.estimate_utime = estimate_utime;
  c.thrust = thrust;
  c.omega_b[0] = wx;
  c.mode = static_cast<std::int8_t>(mode);
  return c;
}

constexpr int kMpc = control_cmd_t::MODE_MPC;
constexpr int kHold = control_cmd_t::MODE_PLAN_HOLD;
constexpr int kFailsafe = control_cmd_t::MODE_FAILSAFE;

TEST(ControlCompare, PairsEachEstimatesFirstCommandAndJudgesModeThrustAndRates) {
  const std::vector<control_cmd_t> a = {
      cmd(100, 9.8, 0.00, kMpc), cmd(100, 1.0, 1.0, kHold),  // later: same plan, not compared
      cmd(200, 9.8, 0.00, kMpc), cmd(300, 9.8, 0.00, kMpc), cmd(400, 9.8, 0.0, kMpc),
      cmd(500, 9.8, 0.00, kMpc), cmd(600, 9.8, 0.0, kMpc),  cmd(0, 9.8, 0.0, kMpc)};
  const std::vector<control_cmd_t> b = {
      cmd(100, 9.8 + 0.29, 0.049, kMpc),  // within both tolerances
      cmd(200, 9.8 + 0.31, 0.0, kMpc),    // thrust off by more than 0.3
      cmd(300, 9.8, -0.051, kMpc),        // a rate off by more than 0.05
      cmd(400, 9.8, 0.0, kFailsafe),      // another mode
      cmd(450, 9.8, 0.0, kMpc),           // no such estimate in a
      cmd(600, std::numeric_limits<double>::quiet_NaN(), 0.0, kMpc),
      cmd(0, 9.8, 0.0, kMpc)};  // no estimate: never paired
  const ControlComparison r = compareControls(a, b);
  EXPECT_EQ(r.estimates_a, 6);
  EXPECT_EQ(r.estimates_b, 6);
  EXPECT_EQ(r.paired, 5);  // 100, 200, 300, 400, 600
  EXPECT_EQ(r.matched, 1);
  EXPECT_EQ(r.mode_mismatches, 1);
  EXPECT_EQ(r.paired_by_mode.at(kMpc), 5);
  EXPECT_DOUBLE_EQ(r.matchPercent(), 20.0);
  EXPECT_NEAR(r.pairedPercent(), 100.0 * 5.0 / 6.0, 1e-12);
  ASSERT_EQ(r.mismatches.size(), 4u);
  EXPECT_EQ(r.mismatches[0].estimate_utime, 200);
  EXPECT_NEAR(r.mismatches[0].thrust_diff_m_s2, 0.31, 1e-12);
  EXPECT_EQ(r.mismatches[1].estimate_utime, 300);
  EXPECT_NEAR(r.mismatches[1].rate_diff_rad_s, 0.051, 1e-12);
  EXPECT_EQ(r.mismatches[2].mode_b, kFailsafe);
  EXPECT_EQ(r.mismatches[3].estimate_utime, 600);  // NaN is never within tolerance
  EXPECT_NEAR(r.max_thrust_diff_m_s2, 0.31, 1e-12);
  EXPECT_NEAR(r.max_rate_diff_rad_s, 0.051, 1e-12);

  ControlTolerance loose;
  loose.thrust_m_s2 = 0.5;
  loose.rate_rad_s = 0.1;
  EXPECT_EQ(compareControls(a, b, loose).matched, 3);
  EXPECT_EQ(compareControls(a, a).matched, 6);
  EXPECT_EQ(compareControls(a, {}).paired, 0);
  EXPECT_DOUBLE_EQ(compareControls(a, {}).matchPercent(), 0.0);
}

/// A log file in the test's temporary directory, removed at the end.
struct TempLog {
  explicit TempLog(const std::string& name)
      : path(::testing::TempDir() + "control_compare_" + std::to_string(::getpid()) + "_" + name +
             ".lcmlog") {}
  ~TempLog() { std::filesystem::remove(path); }
  std::string path;
};

void writeControl(LogWriter& w, std::int64_t event_utime, const control_cmd_t& c) {
  transport::RecordingPublisher p;
  p.publish(transport::kControl, c);
  const auto& data = p.records.back().data;
  w.write(transport::kControl, event_utime, data.data(), static_cast<int>(data.size()));
}

TEST(LogClock, ALogOfAReplayIsReadOnItsMessagesClockAndALiveOneOnItsEventTimes) {
  constexpr std::int64_t kFlight = 1'700'000'000'000'000;   // the flight's utimes
  constexpr std::int64_t kLater = kFlight + 3'600'000'000;  // the replay, an hour later
  TempLog live("live"), replay("replay");
  {
    LogWriter lw(live.path), rw(replay.path);
    const std::int64_t not_flight = 42;
    rw.write("LCM_SELF_TEST", kLater, &not_flight, sizeof not_flight);  // before any flight message
    for (int i = 0; i < 30; ++i) {
      const std::int64_t u = kFlight + 10'000 * i;
      writeControl(lw, u + 300, cmd(u, 9.8, 0.0, kMpc));
      writeControl(rw, kLater + 20'000 * i, cmd(u, 9.8, 0.0, kMpc));  // played at half speed
    }
    // A stamp 5 s ahead (a forgery, or a node's clock gone wrong) does not move the clock.
    writeControl(rw, kLater + 700'000, cmd(kFlight + 5'000'000, 9.8, 0.0, kMpc));
  }
  EXPECT_EQ(detectLogClock(live.path), LogClock::kEvent);
  EXPECT_EQ(detectLogClock(replay.path), LogClock::kMessage);
  std::vector<std::int64_t> live_t, replay_t;
  readLog(live.path,
          [&](const std::string&, std::int64_t t, const void*, int) { live_t.push_back(t); });
  const std::int64_t n = readLog(replay.path, [&](const std::string&, std::int64_t t, const void*,
                                                  int) { replay_t.push_back(t); });
  ASSERT_EQ(live_t.size(), 30u);
  EXPECT_EQ(live_t[7], kFlight + 70'000 + 300);
  ASSERT_EQ(n, 31);  // the self-test event came before any time: skipped
  ASSERT_EQ(replay_t.size(), 31u);
  for (int i = 0; i < 30; ++i)
    EXPECT_EQ(replay_t[static_cast<std::size_t>(i)], kFlight + 10'000 * i + 1000);  // the utime
  EXPECT_EQ(replay_t[30], kFlight + 290'000 + 1000);
  // The comparison reads both the same way.
  EXPECT_EQ(compareControls(readControls(live.path), readControls(replay.path)).matched, 30);
}

}  // namespace
}  // namespace pcvpc::runner
