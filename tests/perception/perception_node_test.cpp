// The node: one TAG per frame, nothing for a payload that is not a frame (counted under its
// reason), counters, and the binary's flags.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <string>

#include "pcvpc/perception/perception_messages.hpp"
#include "pcvpc/perception/perception_node.hpp"
#include "pcvpc/perception/synthetic_tag.hpp"
#include "pcvpc/transport/channels.hpp"

namespace pcvpc::perception {
namespace {

std::vector<std::uint8_t> encode(const image_t& f) {
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(f.getEncodedSize()));
  f.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return buf;
}

tag_detection_t decodeTag(const transport::RecordingPublisher::Record& r) {
  EXPECT_EQ(r.channel, transport::kTag);
  tag_detection_t m;
  EXPECT_EQ(m.decode(r.data.data(), 0, static_cast<int>(r.data.size())),
            static_cast<int>(r.data.size()));
  return m;
}

image_t frameWithTag(std::int64_t utime, std::int64_t seq) {
  testing::SyntheticTagScene s;
  s.p_c = model::Vec3(0.3, -0.2, 4.0);
  s.q_ct = testing::facingCameraQuat(s.p_c, 0.2, 0.3);
  s.utime = utime;
  s.seq = seq;
  return testing::renderSyntheticTag(s);
}

TEST(PerceptionNode, SubscribesCameraOnlyAndHasNoPeriodicWork) {
  PerceptionNode node{PerceptionParams()};
  EXPECT_EQ(node.name(), "perception");
  EXPECT_EQ(node.inputChannels(), std::vector<std::string>{transport::kCamera});
  EXPECT_EQ(node.tickPeriodUs(), 0);
  transport::RecordingPublisher out;
  const auto buf = encode(frameWithTag(1000, 0));
  node.receive(transport::kImu, buf.data(), static_cast<int>(buf.size()), 2000, out);
  EXPECT_TRUE(out.records.empty());
}

TEST(PerceptionNode, AnswersEveryFrameAndDropsWhatIsNotAFrame) {
  PerceptionNode node{PerceptionParams()};
  transport::RecordingPublisher out;
  const auto good = encode(frameWithTag(1000000, 0));
  node.receive(transport::kCamera, good.data(), static_cast<int>(good.size()), 1010000, out);
  // Random bytes, a truncated frame, nothing: not frames. Counted and dropped, no TAG (an answer
  // stamped with the receive time would make the estimator's next real TAG look out of order).
  std::vector<std::uint8_t> junk(1000);
  for (std::size_t i = 0; i < junk.size(); ++i) junk[i] = static_cast<std::uint8_t>(i * 37 + 11);
  node.receive(transport::kCamera, junk.data(), static_cast<int>(junk.size()), 1020000, out);
  const auto good2 = encode(frameWithTag(1033333, 1));
  node.receive(transport::kCamera, good2.data(), static_cast<int>(good2.size()) / 2, 1040000, out);
  node.receive(transport::kCamera, nullptr, 0, 1050000, out);
  // A frame with NaN intrinsics, and one stamped 2 s before the receiver's clock.
  image_t nan = frameWithTag(1055555, 3);
  nan.fx = std::nan("");
  const auto bad_nan = encode(nan);
  node.receive(transport::kCamera, bad_nan.data(), static_cast<int>(bad_nan.size()), 1060000, out);
  const auto old = encode(frameWithTag(1060000 - 2000000, 4));
  node.receive(transport::kCamera, old.data(), static_cast<int>(old.size()), 1065000, out);
  // A decodable frame with a wrong format: a frame, answered with the reason.
  image_t rgb = frameWithTag(1066666, 2);
  rgb.format = "rgb8";
  const auto bad = encode(rgb);
  node.receive(transport::kCamera, bad.data(), static_cast<int>(bad.size()), 1070000, out);

  ASSERT_EQ(out.records.size(), 2u);
  const tag_detection_t m0 = decodeTag(out.records[0]);
  EXPECT_TRUE(m0.detected) << m0.reason;
  EXPECT_EQ(m0.utime, 1000000);
  EXPECT_EQ(m0.processed_utime, 1010000);
  const tag_detection_t m1 = decodeTag(out.records[1]);
  EXPECT_EQ(m1.reason, reason::kBadFormat);
  EXPECT_EQ(m1.utime, 1066666);
  EXPECT_EQ(m1.image_seq, 2);

  const transport::InputCounters& c = node.counters();
  EXPECT_EQ(c.received, 1);
  EXPECT_EQ(c.dropped_decode, 2);  // random bytes (fingerprint), nothing
  EXPECT_EQ(c.dropped_length, 1);  // truncated: the size field claims the whole frame
  EXPECT_EQ(c.dropped_nonfinite, 1);
  EXPECT_EQ(c.dropped_clock, 1);
  EXPECT_EQ(c.dropped_invalid, 1);
  EXPECT_EQ(c.dropped(), 6);
}

TEST(PerceptionNode, OutOfOrderFrameIsAnsweredButNotProcessed) {
  PerceptionNode node{PerceptionParams()};
  transport::RecordingPublisher out;
  for (const std::int64_t t : {2000000, 1900000, 2000000, 2033333}) {
    const auto buf = encode(frameWithTag(t, t / 1000));
    node.receive(transport::kCamera, buf.data(), static_cast<int>(buf.size()), t + 5000, out);
  }
  ASSERT_EQ(out.records.size(), 4u);
  EXPECT_TRUE(decodeTag(out.records[0]).detected);
  EXPECT_EQ(decodeTag(out.records[1]).reason, reason::kOutOfOrder);
  EXPECT_EQ(decodeTag(out.records[1]).utime, 1900000);
  EXPECT_EQ(decodeTag(out.records[2]).reason, reason::kOutOfOrder);
  EXPECT_TRUE(decodeTag(out.records[3]).detected);
  EXPECT_EQ(node.counters().dropped_order, 2);
  EXPECT_EQ(node.counters().received, 2);
}

TEST(PerceptionNode, ProcessedTimeComesFromTheInjectedClock) {
  PerceptionNode node(PerceptionParams(), [] { return std::int64_t{777}; });
  transport::RecordingPublisher out;
  const auto buf = encode(frameWithTag(100, 0));
  node.receive(transport::kCamera, buf.data(), static_cast<int>(buf.size()), 200, out);
  ASSERT_EQ(out.records.size(), 1u);
  EXPECT_EQ(decodeTag(out.records[0]).processed_utime, 777);
  EXPECT_EQ(decodeTag(out.records[0]).utime, 100);
}

TEST(PerceptionNode, OnTheInputsClockProcessedTimeIsTheHandlingTimePlusTheComputeTime) {
  // A log's frames are stamped hours before the process clock; their detections must not be,
  // and the time the frame took here (1.5 ms on this clock) must show, at any playback speed.
  std::int64_t process_clock = 1'000'000'000'000;
  PerceptionNode node(PerceptionParams(), [&] {
    process_clock += 1500;  // read before and after the frame's work
    return process_clock;
  });
  node.useInputClock();
  transport::RecordingPublisher out;
  const auto buf = encode(frameWithTag(100, 0));
  node.receive(transport::kCamera, buf.data(), static_cast<int>(buf.size()), 200, out);
  ASSERT_EQ(out.records.size(), 1u);
  EXPECT_TRUE(decodeTag(out.records[0]).detected);
  EXPECT_EQ(decodeTag(out.records[0]).processed_utime, 200 + 1500);
  // Without a clock: the handling time.
  PerceptionNode bare{PerceptionParams()};
  bare.useInputClock();
  bare.receive(transport::kCamera, buf.data(), static_cast<int>(buf.size()), 200, out);
  EXPECT_EQ(decodeTag(out.records[1]).processed_utime, 200);
}

int runBinary(const std::string& args) {
  const std::string cmd =
      std::string(PCVPC_BINARY_DIR) + "/bin/pcvpc_perception " + args + " >/dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(PerceptionBinary, HelpSucceedsAndABadConfigExitsWithCode2) {
  EXPECT_EQ(runBinary("--help"), 0);
  const std::string path = std::string(PCVPC_BINARY_DIR) + "/perception_bad_config.yaml";
  std::ofstream(path) << "quad_decimate: 0.1\n";
  EXPECT_EQ(runBinary("--config " + path + " --lcm-url memq://"), 2);
  EXPECT_EQ(runBinary("--config /nonexistent/perception.yaml --lcm-url memq://"), 2);
}

}  // namespace
}  // namespace pcvpc::perception
