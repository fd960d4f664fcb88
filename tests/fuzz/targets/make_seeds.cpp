// Writes the seed corpus of every fuzz target: small valid encodings of each type (a 64×48
// image, not 640×480) and length-lying mutants of them.
//   make_seeds OUT_DIR      -> OUT_DIR/<type>/seed_NNN
//
// Mutants: the first ten candidate length fields of each encoding, each told the four lies of
// tests/transport/wire_mutants.hpp.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "sample_messages.hpp"
#include "wire_mutants.hpp"

namespace {

namespace fs = std::filesystem;
namespace test = pcvpc::test;
using test::Bytes;

void write(const fs::path& dir, int* n, const Bytes& b) {
  char name[32];
  std::snprintf(name, sizeof name, "seed_%03d", (*n)++);
  std::ofstream(dir / name, std::ios::binary)
      .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

void writeType(const fs::path& out, const std::string& type, const std::vector<Bytes>& valid) {
  const fs::path dir = out / type;
  fs::create_directories(dir);
  int n = 0;
  for (const Bytes& v : valid) {
    write(dir, &n, v);
    const auto at = test::lengthCandidates(v);
    for (std::size_t k = 0; k < at.size() && k < 10; ++k) {
      for (const std::int32_t lie : test::lyingLengths(test::readI32(v, at[k]))) {
        Bytes m = v;
        test::putI32(&m, at[k], lie);
        write(dir, &n, m);
      }
    }
  }
  std::cout << type << ": " << n << " seeds\n";
}

/// AUTOPILOT_STATUS as the MAVLink bridge writes it: every field set, a status text, utime
/// inside the fuzz targets' clock window.
pcvpc::autopilot_status_t sampleAutopilotStatus() {
  pcvpc::autopilot_status_t m{};
  m.utime = 7000;
  m.flight_id = test::kSampleFlightId;
  m.link_alive = true;
  m.heartbeat_utime = 6500;
  m.autopilot = 12;
  m.vehicle_type = 2;
  m.system_status = 4;
  m.armed = true;
  m.base_mode = 129;
  m.custom_mode = 6 << 16;
  m.px4_main_mode = 6;
  m.px4_sub_mode = 0;
  m.offboard = true;
  m.arm_request = pcvpc::autopilot_status_t::ARM_REQUEST_DONE;
  m.setpoints_sent = 1234;
  m.battery_scale = 1.05;
  m.battery_v = 15.2;
  m.last_ack_command = 176;
  m.last_ack_result = 0;
  m.last_ack_utime = 6800;
  m.last_statustext_severity = 6;
  m.last_statustext = "Armed by external command";
  m.last_statustext_utime = 6900;
  m.timesync_valid = true;
  m.timesync_offset_us = 1700000000000000;
  m.timesync_uncertainty_s = 0.0004;
  m.timesync_rtt_s = 0.0008;
  m.timesync_samples = 12;
  m.frames_received = 5000;
  m.bad_crc = 3;
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: make_seeds OUT_DIR\n";
    return 2;
  }
  using namespace pcvpc;
  using test::encode;
  const fs::path out = argv[1];
  image_t big = test::sampleImage(1);
  big.width = big.stride = 64;
  big.height = 48;
  big.size = 64 * 48;
  big.data.assign(static_cast<std::size_t>(big.size), 128);
  // The target lost while another tag is in view, and a frame with no tag at all.
  tag_detection_t lost = test::sampleTag(2);
  lost.detected = false;
  lost.reason = "other_tag";
  lost.tags.erase(lost.tags.begin());
  lost.num_tags = 1;
  tag_detection_t none = test::sampleTag(3);
  none.detected = false;
  none.reason = "no_tag";
  none.tags.clear();
  none.num_tags = 0;
  writeType(out, "imu_t", {encode(test::sampleImu(1)), encode(test::sampleImu(2))});
  writeType(out, "velocity_t", {encode(test::sampleVelocity(1))});
  writeType(out, "heading_t", {encode(test::sampleHeading(1))});
  writeType(out, "image_t", {encode(test::sampleImage(1)), encode(big)});
  writeType(out, "tag_detection_t", {encode(test::sampleTag(1)), encode(lost), encode(none)});
  writeType(out, "state_estimate_t", {encode(test::sampleEstimate(1))});
  writeType(out, "control_cmd_t", {encode(test::sampleControl(1))});
  writeType(out, "mpc_plan_t", {encode(test::samplePlan(1))});
  writeType(out, "reference_t", {encode(test::sampleReference(1))});
  writeType(out, "truth_t", {encode(test::sampleTruth(1))});
  writeType(out, "sim_status_t", {encode(test::sampleStatus(1))});
  writeType(out, "node_health_t", {encode(test::sampleHealth(1))});
  writeType(out, "autopilot_status_t", {encode(sampleAutopilotStatus())});
  return 0;
}
