// analyseLatency on a log we build with known timing: each stage's latency is what we wrote, the
// matching skips plan-hold commands, estimates of older images, frames without a detection and
// detections the estimator never fused, and a stall marks exactly the frame it overlaps.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <vector>

#include "pcvpc/experiments/latency.hpp"
#include "pcvpc/runner/log_io.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"

namespace pcvpc::experiments {
namespace {

using runner::LogWriter;

template <typename T>
void put(LogWriter& w, const char* channel, std::int64_t t, const T& msg) {
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(msg.getEncodedSize()));
  msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
  w.write(channel, t, buf.data(), static_cast<int>(buf.size()));
}

state_estimate_t estimate(std::int64_t utime, std::int64_t image_utime) {
  state_estimate_t e{};
  e.utime = utime;
  e.q_wb[0] = e.q_cl[0] = 1.0;
  e.distance = 5.0;
  e.feature_valid = true;
  e.image_utime = image_utime;
  return e;
}

control_cmd_t command(std::int64_t utime, std::int64_t estimate_utime, std::int8_t mode) {
  control_cmd_t c{};
  c.utime = utime;
  c.estimate_utime = estimate_utime;
  c.thrust = 9.81;
  c.mode = mode;
  return c;
}

TEST(LatencyAnalysis, RecoversTheStageLatenciesWeWroteAndMarksStalledFrames) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("pcvpc_latency_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "flight.lcmlog").string();
  constexpr std::int64_t kT0 = 1797000000000000, kPeriod = 33333;
  constexpr int kFrames = 20;
  {
    LogWriter w(path);
    for (int k = 0; k < kFrames; ++k) {
      const std::int64_t e = kT0 + k * kPeriod;
      image_t img{};
      img.utime = e;
      img.seq = k;
      img.width = img.height = img.stride = img.size = 1;  // the smallest plausible frame
      img.data = {0};
      img.format = "mono8";
      put(w, transport::kCamera, e + 3000, img);
      // A plan-hold command from the previous estimate, and an estimate of the previous image:
      // neither may be matched to this frame.
      put(w, transport::kControl, e + 3500,
          command(e + 3500, e - kPeriod + 4000, control_cmd_t::MODE_PLAN_HOLD));
      tag_detection_t tag{};
      tag.utime = e;
      tag.processed_utime = e + 5000;
      tag.image_seq = k;
      tag.detected = k != 7;  // frame 7: nothing detected, not a sample
      tag.tag_id = 0;
      tag.q_cl[0] = tag.q_ct[0] = 1.0;
      tag.distance = 5.0;
      put(w, transport::kTag, e + 5200, tag);
      // Frame 9's detection is rejected by the estimator: estimates keep the previous fused image.
      put(w, transport::kStateEstimate, e + 5500,
          estimate(e + 2000, e - (k == 10 ? 2 : 1) * kPeriod));
      put(w, transport::kStateEstimate, e + 6000, estimate(e + 4000, k == 9 ? e - kPeriod : e));
      put(w, transport::kControl, e + 7000,
          command(e + 7000, e + 4000, control_cmd_t::MODE_PLAN_HOLD));
      // The last frame's fresh CONTROL never comes (the flight ended): counted, not timed.
      if (k + 1 < kFrames) {
        put(w, transport::kControl, e + 9000 + 100 * k,
            command(e + 9000, e + 4000, control_cmd_t::MODE_MPC));
      }
    }
  }
  // One 30 ms stall inside frame 12's window (exposure .. CONTROL), one 3 ms stall (too short).
  const std::vector<bench::Stall> stalls = {{kT0 + 12 * kPeriod + 1000, 30.0, 1},
                                            {kT0 + 15 * kPeriod + 1000, 3.0, 0}};
  const LatencyAnalysis a = analyseLatency(path, stalls);
  EXPECT_EQ(a.detections, kFrames - 1);
  EXPECT_EQ(a.unfused_detections, 1);
  EXPECT_EQ(a.unanswered_detections, 1);
  ASSERT_EQ(a.frames.size(), static_cast<std::size_t>(kFrames - 3));
  std::size_t i = 0;
  for (int k = 0; k < kFrames; ++k) {
    if (k == 7 || k == 9 || k == kFrames - 1) continue;
    EXPECT_EQ(a.frames[i].exposure_utime, kT0 + k * kPeriod);
    EXPECT_EQ(a.frames[i].stall, k == 12);
    EXPECT_NEAR(a.frames[i].control_ms, 9.0 + 0.1 * k, 1e-9) << k;
    EXPECT_NEAR(a.frames[i].camera_ms, 3.0, 1e-9);
    EXPECT_NEAR(a.frames[i].tag_ready_ms, 5.0, 1e-9);
    EXPECT_NEAR(a.frames[i].tag_ms, 5.2, 1e-9);
    EXPECT_NEAR(a.frames[i].estimate_ms, 6.0, 1e-9);
    ++i;
  }
  EXPECT_EQ(a.stallFrames(), 1);
  using Frame = LatencyAnalysis::Frame;
  const bench::Samples clear = a.stage(&Frame::control_ms, true);
  EXPECT_EQ(clear.size(), a.frames.size() - 1);
  for (double v : clear.values()) EXPECT_GT(std::abs(v - (9.0 + 0.1 * 12)), 1e-6);
  EXPECT_NEAR(a.stage(&Frame::tag_ms).percentile(50), 5.2, 1e-9);
  ASSERT_EQ(a.channels.count(transport::kCamera), 1u);
  EXPECT_NEAR(a.channels.at(transport::kCamera).rate_hz, 1e6 / kPeriod, 1e-6);
  EXPECT_EQ(a.channels.at(transport::kControl).messages, 3 * kFrames - 1);
  std::filesystem::remove_all(dir);
}

TEST(LatencyAnalysis, DetectionsBeforeTheFirstFreshPlanWaitedForArmingAndAreNotTimed) {
  // The controller arms 1 s into the stream: until then its commands are MODE_IDLE. A detection
  // fused before the first fresh plan's estimate is not an image → command latency (it would
  // read as up to 1 s); afterwards every frame is answered 9 ms after its exposure.
  const auto dir =
      std::filesystem::temp_directory_path() / ("pcvpc_latency_arm_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "flight.lcmlog").string();
  constexpr std::int64_t kT0 = 1797000000000000, kPeriod = 33333;
  constexpr int kFrames = 60, kArmedFrom = 30;  // frame 30 is at 1.0 s
  {
    LogWriter w(path);
    for (int k = 0; k < kFrames; ++k) {
      const std::int64_t e = kT0 + k * kPeriod;
      tag_detection_t tag{};
      tag.utime = e;
      tag.processed_utime = e + 5000;
      tag.image_seq = k;
      tag.detected = true;
      tag.q_cl[0] = tag.q_ct[0] = 1.0;
      tag.distance = 5.0;
      put(w, transport::kTag, e + 5200, tag);
      put(w, transport::kStateEstimate, e + 6000, estimate(e + 4000, e));
      put(w, transport::kControl, e + 9000,
          command(e + 9000, e + 4000,
                  k < kArmedFrom ? control_cmd_t::MODE_IDLE : control_cmd_t::MODE_MPC));
    }
  }
  const LatencyAnalysis a = analyseLatency(path);
  EXPECT_EQ(a.before_first_plan_detections, kArmedFrom);
  ASSERT_EQ(a.frames.size(), static_cast<std::size_t>(kFrames - kArmedFrom));
  for (const auto& f : a.frames) EXPECT_NEAR(f.control_ms, 9.0, 1e-9);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pcvpc::experiments
