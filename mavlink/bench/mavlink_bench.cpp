// `pcvpc_bench mavlink`: what a CONTROL costs on its way to the autopilot. Three stages, each
// timed in batches (the mean per call of a batch; percentiles over batches) and call by call
// (tail latency, clock overhead of ~20 ns included):
//   encode  — SET_ATTITUDE_TARGET into a MAVLink 2 frame (FrameWriter: payload, truncation, CRC)
//   bridge  — MavlinkBridge::onControl: mode check, B → FRD rates, thrust mapping, encode, send
//             (to a sink that reads the frame)
//   node    — MavlinkBridgeNode::receive of the encoded LCM payload: checked decode, order gate,
//             an empty link drained, then the bridge
// Prints ns per call; JSON last line.

#include <array>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "pcvpc/bench/bench.hpp"
#include "pcvpc/control_cmd_t.hpp"
#include "pcvpc/mavlink/bridge.hpp"
#include "pcvpc/mavlink/bridge_node.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/publisher.hpp"

namespace {

using namespace pcvpc::mavlink;

/// Reads one byte of every frame so that sending cannot be optimised away.
class SinkOut : public Link {
 public:
  Result send(const std::uint8_t* data, std::size_t n) override {
    sum_ += data[n / 2];
    return Result::kSent;
  }
  std::size_t receive(std::uint8_t*, std::size_t) override { return 0; }
  bool datagrams() const override { return true; }
  int fd() const override { return -1; }
  std::string describe() const override { return "bench sink"; }
  unsigned sum() const { return sum_; }

 private:
  unsigned sum_ = 0;
};

class NullPublisher : public pcvpc::transport::Publisher {
 public:
  void publishRaw(const std::string&, const void*, int) override {}
};

pcvpc::control_cmd_t command(int i) {
  pcvpc::control_cmd_t c{};
  c.utime = 1700000000000000 + 10000LL * i;
  c.thrust = 9.0 + 0.001 * (i % 1000);
  c.omega_b[0] = 0.1 + 1e-4 * (i % 97);
  c.omega_b[1] = -0.2;
  c.omega_b[2] = 0.3;
  c.mode = pcvpc::control_cmd_t::MODE_MPC;
  return c;
}

template <class Fn>
void timeStage(const Fn& fn, pcvpc::bench::Samples* batch_ns, pcvpc::bench::Samples* call_ns) {
  constexpr int kBatches = 300, kBatch = 1000, kCalls = 100000;
  int i = 0;
  for (int b = 0; b < 30; ++b)
    for (int k = 0; k < kBatch; ++k) fn(i++);  // warm-up
  for (int b = 0; b < kBatches; ++b) {
    pcvpc::bench::Stopwatch sw;
    for (int k = 0; k < kBatch; ++k) fn(i++);
    batch_ns->add(sw.elapsedUs() * 1e3 / kBatch);
  }
  for (int k = 0; k < kCalls; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    fn(i++);
    call_ns->add(
        std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count());
  }
}

}  // namespace

PCVPC_REGISTER_BENCH(mavlink, "CONTROL -> SET_ATTITUDE_TARGET encode in the bridge [ns per call]") {
  pcvpc::bench::pinToOneCore();
  BridgeParams params;
  SinkOut out;
  MavlinkBridge bridge(params, false, out);
  FrameWriter writer(1, 191);
  std::array<std::uint8_t, kMaxFrameLength> frame;
  NullPublisher pub;
  auto node_link = std::make_unique<SinkOut>();
  const SinkOut* node_out = node_link.get();
  MavlinkBridgeNode node(params, false, std::move(node_link));
  std::vector<pcvpc::control_cmd_t> cmds;
  // Distinct, increasing CONTROL stamps near the clock the node is given.
  constexpr int kDistinct = 4096;
  for (int k = 0; k < kDistinct; ++k) cmds.push_back(command(k));

  volatile int sink = 0;
  pcvpc::bench::Samples enc_b, enc_c, br_b, br_c, node_b, node_c;
  timeStage(
      [&](int i) {
        const auto sp = bridge.setpointFor(cmds[static_cast<std::size_t>(i % kDistinct)], 0);
        sink = sink + writer.write(*sp, frame.data());
      },
      &enc_b, &enc_c);
  timeStage([&](int i) { bridge.onControl(cmds[static_cast<std::size_t>(i % kDistinct)], 0); },
            &br_b, &br_c);
  // The node's order gate wants increasing utimes: stamp each call's command afresh.
  timeStage(
      [&](int i) {
        pcvpc::control_cmd_t c = command(i);
        std::array<std::uint8_t, 256> buf;
        const int n = c.encode(buf.data(), 0, static_cast<int>(buf.size()));
        node.receive(pcvpc::transport::kControl, buf.data(), n, c.utime, pub);
      },
      &node_b, &node_c);

  std::printf("%-8s %12s %12s %12s %12s %12s\n", "stage", "batch p50", "batch p99", "call p50",
              "call p99", "call p99.9");
  auto row = [](const char* name, const pcvpc::bench::Samples& b, const pcvpc::bench::Samples& c) {
    std::printf("%-8s %12.1f %12.1f %12.1f %12.1f %12.1f\n", name, b.percentile(50),
                b.percentile(99), c.percentile(50), c.percentile(99), c.percentile(99.9));
  };
  row("encode", enc_b, enc_c);
  row("bridge", br_b, br_c);
  row("node", node_b, node_c);
  std::printf(
      "(ns per call; node includes lcm-gen's encode of the CONTROL payload; setpoints "
      "sent by the bridge %lld, by the node %lld; sinks %u %u)\n",
      static_cast<long long>(bridge.status(0).setpoints_sent),
      static_cast<long long>(node.bridge().status(0).setpoints_sent), out.sum() % 10,
      node_out->sum() % 10);

  pcvpc::bench::JsonLine j;
  j.add("bench", std::string("mavlink"))
      .add("encode_p50_ns", enc_b.percentile(50))
      .add("encode_p99_ns", enc_b.percentile(99))
      .add("bridge_p50_ns", br_b.percentile(50))
      .add("bridge_p99_ns", br_b.percentile(99))
      .add("bridge_call_p99_ns", br_c.percentile(99))
      .add("bridge_call_p999_ns", br_c.percentile(99.9))
      .add("node_p50_ns", node_b.percentile(50))
      .add("node_p99_ns", node_b.percentile(99))
      .add("node_call_p99_ns", node_c.percentile(99))
      .add("node_call_p999_ns", node_c.percentile(99.9));
  j.print();
  return 0;
}
