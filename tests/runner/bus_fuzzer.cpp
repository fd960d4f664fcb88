// pcvpc_bus_fuzzer: publishes malformed messages on every flight channel while a real-time flight
// runs, for the bus test (multiprocess_test.sh malformed).
//   pcvpc_bus_fuzzer --lcm-url URL --rate 800 --duration 10 [--seed 1]
// Stops at the end of --duration or on SIGINT/SIGTERM, then prints what it sent.
//
// Each message is a valid encoding of the channel's type, stamped with the current wall clock,
// then broken one of three ways:
//  - length-lying: a candidate length field told one of the lies of wire_mutants.hpp;
//  - truncated: cut anywhere after the fingerprint (CAMERA: a full 640×480 frame, cut);
//  - bit-flipped: 1–8 random bits flipped after the fingerprint.
// A mutant that decodeChecked() still accepts is a well-formed, plausible forgery (a finite,
// in-range message from another process), which input validation cannot and does not claim to
// stop: those are not sent (and counted as skipped).
// Every message but the truncated CAMERA frames is at most 2 kB. Prints what it sent per channel.
#include <lcm/lcm-cpp.hpp>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdint>
#include <functional>
#include <iostream>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/flight.hpp"
#include "pcvpc/transport/lcm_binding.hpp"
#include "sample_messages.hpp"
#include "wire_mutants.hpp"

namespace {

using namespace pcvpc;
using test::Bytes;

/// One flight channel: a fresh valid encoding stamped `utime`, and whether decodeChecked of the
/// channel's type accepts a payload (at the receiver clock `now`).
/// The flight the messages claim to belong to (--flight-id, else $PCVPC_FLIGHT_ID): a process of
/// the flight misbehaving, whose messages the nodes must judge rather than drop as foreign.
std::int64_t g_flight_id = 0;

struct Channel {
  std::string name;
  std::function<Bytes(std::int64_t utime)> valid;
  std::function<bool(const Bytes&, std::int64_t now)> accepted;
  Bytes truncation_source;  // filled per message for CAMERA: the full frame to cut
};

template <class Msg>
Channel channel(const std::string& name, Msg sample) {
  Channel c;
  c.name = name;
  c.valid = [sample](std::int64_t utime) {
    Msg m = sample;
    m.utime = utime;
    m.flight_id = g_flight_id;
    return test::encode(m);
  };
  c.accepted = [](const Bytes& b, std::int64_t now) {
    transport::InputCounters counters;
    return transport::decodeChecked<Msg>(b.data(), static_cast<int>(b.size()), now, &counters)
        .has_value();
  };
  return c;
}

mpc_plan_t planOf(int horizon) {
  mpc_plan_t m = test::samplePlan(1);
  m.horizon = horizon;
  m.num_nodes = horizon + 1;
  m.x = test::rows(horizon + 1, 12, 1);
  m.u = test::rows(horizon, 4, 1);
  m.s_pred = test::rows(horizon + 1, 2, 1);
  return m;
}

node_health_t healthOf(const std::string& node) {
  node_health_t m = test::sampleHealth(1);
  m.node = node;
  return m;
}

image_t imageOf(int w, int h) {
  image_t m = test::sampleImage(1);
  m.width = m.stride = w;
  m.height = h;
  m.cx = 0.5 * (w - 1);
  m.cy = 0.5 * (h - 1);
  m.size = w * h;
  m.data.assign(static_cast<std::size_t>(m.size), 100);
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Publish malformed messages on every flight channel"};
  std::string url;
  double rate_hz = 800, duration_s = 10;
  std::uint64_t seed = 1;
  app.add_option("--lcm-url", url)->required();
  app.add_option("--rate", rate_hz, "messages per second, all channels together")
      ->check(CLI::Range(1.0, 100000.0));
  app.add_option("--duration", duration_s, "seconds")->check(CLI::Range(0.1, 3600.0));
  app.add_option("--seed", seed);
  std::int64_t flight_id = 0;
  app.add_option("--flight-id", flight_id, "the flight id the messages carry ($PCVPC_FLIGHT_ID)");
  CLI11_PARSE(app, argc, argv);
  g_flight_id = transport::resolveFlightId(flight_id);

  lcm::LCM lcm(url);
  if (!lcm.good()) {
    std::cerr << "bus_fuzzer: cannot open LCM at " << url << std::endl;
    return 1;
  }
  std::vector<Channel> channels = {
      channel(transport::kCamera, imageOf(32, 32)),  // 1 kB of pixels: ≤ 2 kB encoded
      channel(transport::kImu, test::sampleImu(1)),
      channel(transport::kVelocity, test::sampleVelocity(1)),
      channel(transport::kHeading, test::sampleHeading(1)),
      channel(transport::kTag, test::sampleTag(1)),
      channel(transport::kStateEstimate, test::sampleEstimate(1)),
      channel(transport::kControl, test::sampleControl(1)),
      channel(transport::kMpcPlan, planOf(5)),  // ≤ 2 kB (the flown horizon 20 is 3 kB)
      channel(transport::kReference, test::sampleReference(1)),
      channel(transport::kSimStatus, test::sampleStatus(1)),
      channel(transport::kNodeHealth, healthOf("bus_fuzzer")),  // never a real node's name
  };
  image_t full = imageOf(640, 480);

  std::mt19937_64 rng(seed);
  struct Tally {
    long lying = 0, truncated = 0, flipped = 0, skipped = 0;
    std::size_t max_bytes = 0;
  };
  std::map<std::string, Tally> tally;
  const auto period = std::chrono::duration<double>(1.0 / rate_hz);
  const auto t0 = std::chrono::steady_clock::now();
  auto next = t0;
  long sent = 0;
  const volatile bool& stop = transport::installStopFlag();
  for (std::size_t k = 0;
       !stop && std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(duration_s);
       ++k) {
    Channel& ch = channels[k % channels.size()];
    Tally& t = tally[ch.name];
    const std::int64_t now = transport::wallUtime();
    Bytes b = ch.valid(now);
    long* kind = nullptr;  // the tally this message counts in once sent
    switch (rng() % 3) {
      case 0: {
        const auto at = test::lengthCandidates(b);
        if (!at.empty()) {
          const std::size_t i = at[rng() % at.size()];
          const auto lies = test::lyingLengths(test::readI32(b, i));
          test::putI32(&b, i, lies[rng() % lies.size()]);
          kind = &t.lying;
          break;
        }
        [[fallthrough]];  // a type without length fields: lie by truncation instead
      }
      case 1:
        if (ch.name == transport::kCamera) {
          full.utime = now;
          full.flight_id = g_flight_id;
          b = test::encode(full);
        }
        b.resize(8 + rng() % (b.size() - 8));
        kind = &t.truncated;
        break;
      default:
        for (int f = 0, flips = 1 + static_cast<int>(rng() % 8); f < flips; ++f) {
          b[8 + rng() % (b.size() - 8)] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
        }
        kind = &t.flipped;
    }
    // A mutant the receivers accept is a plausible forgery, not a malformed message: not sent.
    // (Rewriting an int32 that only looked like a length, inside a double, can make one too.)
    if (ch.accepted(b, now)) {
      ++t.skipped;
      continue;
    }
    ++*kind;
    t.max_bytes = std::max(t.max_bytes, b.size());
    lcm.publish(ch.name, b.data(), static_cast<unsigned>(b.size()));
    ++sent;
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    std::this_thread::sleep_until(next);
  }
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const auto& [name, t] : tally) {
    std::cout << "bus_fuzzer " << name << ": lying " << t.lying << ", truncated " << t.truncated
              << ", bit-flipped " << t.flipped << " (plausible forgeries not sent " << t.skipped
              << "), largest " << t.max_bytes << " bytes\n";
  }
  std::cout << "bus_fuzzer: sent " << sent << " malformed messages in " << elapsed << " s ("
            << static_cast<double>(sent) / elapsed << " /s)" << std::endl;
  return 0;
}
