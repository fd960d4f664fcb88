// Test peer for the two-process udpm:// round trip.
//   lcm_peer echo URL SECONDS   republishes every RT_<type> payload on RT_<type>_ECHO
//   lcm_peer send URL SECONDS   publishes one sample of every type on RT_<type> until each echo
//                               comes back byte-identical; exit 0 on success, 1 on timeout.
#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>

#include "sample_messages.hpp"

namespace {

using Clock = std::chrono::steady_clock;

struct Echo {
  lcm::LCM* lcm;
  void onMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    if (channel.size() > 5 && channel.compare(channel.size() - 5, 5, "_ECHO") == 0) return;
    lcm->publish(channel + "_ECHO", rbuf->data, rbuf->data_size);
  }
};

struct Collector {
  std::map<std::string, std::vector<std::uint8_t>> got;
  void onMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    const auto* p = static_cast<const std::uint8_t*>(rbuf->data);
    got[channel.substr(0, channel.size() - 5)] = std::vector<std::uint8_t>(p, p + rbuf->data_size);
  }
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: lcm_peer echo|send URL SECONDS\n");
    return 2;
  }
  const std::string mode = argv[1];
  lcm::LCM lcm(argv[2]);
  if (!lcm.good()) {
    std::fprintf(stderr, "lcm_peer: cannot open %s\n", argv[2]);
    return 1;
  }
  const auto deadline = Clock::now() + std::chrono::duration<double>(std::atof(argv[3]));
  if (mode == "echo") {
    Echo echo{&lcm};
    lcm.subscribe("RT_.*", &Echo::onMessage, &echo);
    while (Clock::now() < deadline) lcm.handleTimeout(50);
    return 0;
  }
  Collector col;
  lcm.subscribe("RT_.*_ECHO", &Collector::onMessage, &col);
  const auto samples = pcvpc::test::allSamples(7);
  while (Clock::now() < deadline) {
    for (const auto& s : samples) {
      const std::string ch = "RT_" + s.first;
      if (col.got.count(ch) == 0)
        lcm.publish(ch, s.second.data(), static_cast<unsigned>(s.second.size()));
    }
    const auto until = Clock::now() + std::chrono::milliseconds(100);
    while (Clock::now() < until) lcm.handleTimeout(10);
    std::size_t ok = 0;
    for (const auto& s : samples) {
      auto it = col.got.find("RT_" + s.first);
      if (it != col.got.end()) {
        if (it->second != s.second) {
          std::fprintf(stderr, "lcm_peer: %s came back different\n", s.first.c_str());
          return 1;
        }
        ++ok;
      }
    }
    if (ok == samples.size()) {
      std::printf("lcm_peer: all %zu types round-tripped\n", ok);
      return 0;
    }
  }
  std::fprintf(stderr, "lcm_peer: timeout, %zu of %zu types came back\n", col.got.size(),
               samples.size());
  return 1;
}
