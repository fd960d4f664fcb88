// `pcvpc_bench flight_id`: what keeping one flight per bus costs per message. Every message a
// node publishes goes through FlightStampingPublisher (copy the payload, write bytes 16..23) and
// every input through FlightGate::admit (peek bytes 16..23) before the node sees it. Timed on the
// largest message, a 640×480 mono8 CAMERA (encoded by lcm-gen), and on a STATE_ESTIMATE, against
// publishing the same encoded bytes without the stamp. Batch means [ns per message], percentiles
// over batches; JSON last line.

#include <cstdio>
#include <string>
#include <vector>

#include "pcvpc/bench/bench.hpp"
#include "pcvpc/image_t.hpp"
#include "pcvpc/state_estimate_t.hpp"
#include "pcvpc/transport/flight.hpp"
#include "pcvpc/transport/publisher.hpp"

namespace {

using namespace pcvpc::transport;

/// Reads one byte of every payload, so the publish cannot be optimised away.
class SinkPublisher : public Publisher {
 public:
  void publishRaw(const std::string&, const void* data, int size) override {
    sum_ += static_cast<const unsigned char*>(data)[size / 2];
  }
  unsigned sum() const { return sum_; }

 private:
  unsigned sum_ = 0;
};

template <class Msg>
std::vector<std::uint8_t> encoded(const Msg& m) {
  std::vector<std::uint8_t> b(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

template <class Fn>
pcvpc::bench::Samples timeBatches(int batches, int batch_size, const Fn& fn) {
  pcvpc::bench::Samples ns;
  for (int b = 0; b < batches; ++b) {
    pcvpc::bench::Stopwatch sw;
    for (int i = 0; i < batch_size; ++i) fn(i);
    ns.add(sw.elapsedUs() * 1e3 / batch_size);
  }
  return ns;
}

}  // namespace

PCVPC_REGISTER_BENCH(flight_id, "flight id stamp and gate per message [ns per message]") {
  pcvpc::bench::pinToOneCore();
  const FlightId id = flightIdFromSeed(7);
  pcvpc::image_t img{};
  img.flight_id = id;  // the gate's own flight: delivered
  img.width = 640;
  img.height = 480;
  img.stride = img.width;
  img.format = "mono8";
  img.size = img.stride * img.height;
  img.data.assign(static_cast<std::size_t>(img.size), 128);
  const std::vector<std::uint8_t> camera = encoded(img);
  pcvpc::state_estimate_t est{};
  est.flight_id = id;
  const std::vector<std::uint8_t> estimate = encoded(est);

  SinkPublisher sink;
  FlightStampingPublisher stamping(sink, id);
  FlightGate gate(id);
  const auto plain = [&](const std::vector<std::uint8_t>& b) {
    return [&](int) { sink.publishRaw("X", b.data(), static_cast<int>(b.size())); };
  };
  const auto stamped = [&](const std::vector<std::uint8_t>& b) {
    return [&](int) { stamping.publishRaw("X", b.data(), static_cast<int>(b.size())); };
  };
  int delivered = 0;
  const auto admit = [&](const std::vector<std::uint8_t>& b) {
    return [&](int i) {
      delivered += gate.admit(b.data(), static_cast<int>(b.size()), std::nullopt, i) ==
                   FlightGate::Verdict::kDeliver;
    };
  };
  timeBatches(20, 50, stamped(camera));  // warm up

  struct Row {
    const char* what;
    pcvpc::bench::Samples s;
  };
  const Row rows[] = {
      {"camera publish", timeBatches(200, 50, plain(camera))},
      {"camera stamp+publish", timeBatches(200, 50, stamped(camera))},
      {"camera gate", timeBatches(200, 2000, admit(camera))},
      {"estimate publish", timeBatches(200, 2000, plain(estimate))},
      {"estimate stamp+publish", timeBatches(200, 2000, stamped(estimate))},
      {"estimate gate", timeBatches(200, 2000, admit(estimate))},
  };
  std::printf("CAMERA %zu bytes, STATE_ESTIMATE %zu bytes\n", camera.size(), estimate.size());
  std::printf("%-24s %10s %10s\n", "per message", "p50 [ns]", "p99 [ns]");
  pcvpc::bench::JsonLine j;
  j.add("bench", std::string("flight_id"));
  for (const Row& r : rows) {
    std::printf("%-24s %10.1f %10.1f\n", r.what, r.s.percentile(50), r.s.percentile(99));
    std::string key = r.what;
    for (char& c : key) c = (c == ' ' || c == '+') ? '_' : c;
    j.add(key + "_p50_ns", r.s.percentile(50)).add(key + "_p99_ns", r.s.percentile(99));
  }
  std::printf("(sink checksum %u; %d of the gate's inputs delivered)\n", sink.sum(), delivered);
  j.print();
  return 0;
}
