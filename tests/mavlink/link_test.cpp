// The bridge node end to end over real wires, in real time, with the fake autopilot in this
// process: UDP on 127.0.0.1 (udp:// sending to the autopilot's port, udpin:// listening and
// replying to the sender) and a serial link over a pty pair. CONTROL in → SET_ATTITUDE_TARGET
// out with FRD rates and normalised thrust; HIGHRES_IMU in → IMU on the stack's bus in B on the
// stack's clock; no COMMAND_LONG arm without --arm.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <pty.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <string>
#include <thread>

#include "fake_autopilot.hpp"
#include "pcvpc/control_cmd_t.hpp"
#include "pcvpc/imu_t.hpp"
#include "pcvpc/mavlink/bridge_node.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"
#include "pcvpc/transport/publisher.hpp"

namespace pcvpc::mavlink {
namespace {

std::int64_t realtimeUs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return std::int64_t{ts.tv_sec} * 1000000 + ts.tv_nsec / 1000;
}

/// A UDP socket of the fake autopilot on 127.0.0.1 (port 0: any free one).
struct UdpPeer {
  explicit UdpPeer(int port = 0) {
    fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    EXPECT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    socklen_t len = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    this->port = ntohs(a.sin_port);
  }
  ~UdpPeer() { ::close(fd); }
  void sendTo(const std::vector<std::uint8_t>& b, const sockaddr_in& to) const {
    ::sendto(fd, b.data(), b.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  }
  int fd = -1;
  int port = 0;
};

sockaddr_in loopback(int port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  return a;
}

/// A port that was free a moment ago (bound, read, released).
int freePort() {
  UdpPeer p;
  return p.port;
}

control_cmd_t hoverCommand(std::int64_t utime) {
  control_cmd_t c{};
  c.utime = utime;
  c.thrust = 1.5 * 9.81;
  c.omega_b[0] = 0.25;
  c.omega_b[1] = -0.5;
  c.omega_b[2] = 1.0;
  c.mode = control_cmd_t::MODE_MPC;
  return c;
}

/// Runs node and autopilot for `seconds` of real time: the node ticks every millisecond, the
/// autopilot heartbeats at 1 Hz and samples its IMU at 200 Hz, CONTROL arrives at 50 Hz.
/// `pump(now)` moves the autopilot's bytes; `send_first` makes the autopilot speak first.
struct Flight {
  MavlinkBridgeNode& node;
  test::FakeAutopilot& ap;
  transport::RecordingPublisher lcm;
  std::vector<std::int64_t> imu_sample_utimes;

  void run(double seconds, const std::function<void(std::int64_t)>& pump) {
    const std::int64_t t0 = realtimeUs();
    std::int64_t next_hb = t0, next_imu = t0, next_ctl = t0 + 100000;
    const float acc[3] = {0.5F, 0.25F, -9.81F};
    const float gyro[3] = {0.125F, 0.0625F, -0.25F};
    while (true) {
      const std::int64_t now = realtimeUs();
      if (now - t0 > static_cast<std::int64_t>(seconds * 1e6)) break;
      pump(now);
      if (now >= next_hb) {
        ap.sendHeartbeat();
        next_hb += 1000000;
      }
      if (now >= next_imu) {
        ap.sendImu(now, acc, gyro);
        imu_sample_utimes.push_back(now);
        next_imu += 5000;
      }
      if (now >= next_ctl) {
        const control_cmd_t c = hoverCommand(now);
        std::array<std::uint8_t, 256> b;
        const int n = c.encode(b.data(), 0, static_cast<int>(b.size()));
        node.receive(transport::kControl, b.data(), n, now, lcm);
        next_ctl += 20000;
      }
      node.tick(now, lcm);
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
  }
};

/// What every wire must show after the flight.
void expectBridged(const Flight& f, const test::FakeAutopilot& ap) {
  const auto sp = ap.received<SetAttitudeTarget>();
  ASSERT_GT(sp.size(), 30u);
  for (const auto& s : sp) {
    EXPECT_FLOAT_EQ(s.thrust, 0.75F);          // 1.5 g · hover_thrust 0.5
    EXPECT_FLOAT_EQ(s.body_roll_rate, 0.25F);  // B (0.25, −0.5, 1) → FRD (0.25, 0.5, −1)
    EXPECT_FLOAT_EQ(s.body_pitch_rate, 0.5F);
    EXPECT_FLOAT_EQ(s.body_yaw_rate, -1.0F);
    EXPECT_EQ(s.type_mask, attitude_target_typemask::kAttitudeIgnore);
  }
  EXPECT_TRUE(ap.received<Heartbeat>().size() >= 1u);
  for (const CommandLong& c : ap.received<CommandLong>()) {
    EXPECT_NE(c.command, mav_cmd::kComponentArmDisarm);
    EXPECT_NE(c.command, mav_cmd::kDoSetMode);
  }
  int imus = 0;
  for (const auto& r : f.lcm.records) {
    if (r.channel != transport::kImu) continue;
    transport::InputCounters c;
    const auto got = transport::decodeChecked<imu_t>(r.data.data(), static_cast<int>(r.data.size()),
                                                     transport::kNoReceiverClock, &c);
    ASSERT_TRUE(got.has_value());
    const imu_t& m = *got;
    ++imus;
    EXPECT_FLOAT_EQ(m.accel[0], 0.5F);
    EXPECT_FLOAT_EQ(m.accel[1], -0.25F);
    EXPECT_FLOAT_EQ(m.accel[2], 9.81F);
    EXPECT_FLOAT_EQ(m.gyro[0], 0.125F);
    EXPECT_FLOAT_EQ(m.gyro[1], -0.0625F);
    EXPECT_FLOAT_EQ(m.gyro[2], 0.25F);
    // On the stack's clock: within the time sync's bound of a sample time the autopilot used.
    std::int64_t nearest = INT64_MAX;
    for (const std::int64_t t : f.imu_sample_utimes) {
      nearest = std::min<std::int64_t>(nearest, std::llabs(t - m.utime));
    }
    EXPECT_LE(nearest, 2000) << "IMU utime " << m.utime;
  }
  EXPECT_GT(imus, 100);
  const autopilot_status_t s = f.node.bridge().status(realtimeUs());
  EXPECT_TRUE(s.link_alive);
  EXPECT_TRUE(s.timesync_valid);
  EXPECT_EQ(s.bad_crc, 0);
  EXPECT_EQ(s.send_errors, 0);
  EXPECT_GT(f.node.counters().received, 30);
}

TEST(MavlinkLink, BridgeNodeSendsToTheAutopilotOverUdpOnLoopback) {
  UdpPeer ap_sock;  // the autopilot's port, as PX4 SITL's onboard link listens on one
  const std::int64_t boot_offset = realtimeUs() - 42000000;
  test::FakeAutopilot ap(boot_offset);
  sockaddr_in bridge_addr{};
  bool bridge_known = false;
  ap.sendBytes = [&](const std::vector<std::uint8_t>& b) {
    if (bridge_known) ap_sock.sendTo(b, bridge_addr);
  };
  MavlinkBridgeNode node(
      BridgeParams{}, false,
      openLink(parseLinkAddress("udp://127.0.0.1:" + std::to_string(ap_sock.port))));
  Flight f{node, ap, {}, {}};
  f.run(1.5, [&](std::int64_t now) {
    std::array<std::uint8_t, 2048> buf;
    while (true) {
      sockaddr_in from{};
      socklen_t len = sizeof from;
      const ssize_t n = ::recvfrom(ap_sock.fd, buf.data(), buf.size(), 0,
                                   reinterpret_cast<sockaddr*>(&from), &len);
      if (n <= 0) break;
      bridge_addr = from;  // the bridge's ephemeral port
      bridge_known = true;
      ap.receive(buf.data(), static_cast<std::size_t>(n), now, true);
    }
  });
  expectBridged(f, ap);
  EXPECT_EQ(node.bridge().timeSync().valid(), true);
  EXPECT_LE(std::llabs(node.bridge().timeSync().offsetUs() - boot_offset),
            node.bridge().timeSync().uncertaintyUs() + 1);
}

TEST(MavlinkLink, BridgeNodeListensOnUdpinAndRepliesToTheSender) {
  const int port = freePort();
  MavlinkBridgeNode node(BridgeParams{}, false,
                         openLink(parseLinkAddress("udpin://127.0.0.1:" + std::to_string(port))));
  UdpPeer ap_sock;
  test::FakeAutopilot ap(realtimeUs() - 7000000);
  ap.sendBytes = [&](const std::vector<std::uint8_t>& b) { ap_sock.sendTo(b, loopback(port)); };
  // Before the autopilot speaks the bridge has nowhere to send: not an error.
  transport::RecordingPublisher quiet;
  node.tick(realtimeUs(), quiet);
  EXPECT_EQ(node.bridge().status(realtimeUs()).send_errors, 0);
  EXPECT_EQ(node.bridge().status(realtimeUs()).frames_sent, 0);
  Flight f{node, ap, {}, {}};
  f.run(1.5, [&](std::int64_t now) {
    std::array<std::uint8_t, 2048> buf;
    while (true) {
      const ssize_t n = ::recv(ap_sock.fd, buf.data(), buf.size(), 0);
      if (n <= 0) break;
      ap.receive(buf.data(), static_cast<std::size_t>(n), now, true);
    }
  });
  expectBridged(f, ap);
}

TEST(MavlinkLink, BridgeNodeOverASerialPtyPair) {
  int master = -1, slave = -1;
  char name[256] = {0};
  ASSERT_EQ(::openpty(&master, &slave, name, nullptr, nullptr), 0);
  // The bridge opens the device by name, as it would /dev/ttyACM0, and puts it in raw mode.
  MavlinkBridgeNode node(BridgeParams{}, false,
                         openLink(parseLinkAddress(std::string("serial:") + name + ":921600")));
  ::close(slave);
  ::fcntl(master, F_SETFL, ::fcntl(master, F_GETFL) | O_NONBLOCK);
  test::FakeAutopilot ap(realtimeUs() - 3000000);
  ap.sendBytes = [&](const std::vector<std::uint8_t>& b) {
    std::size_t off = 0;
    while (off < b.size()) {
      const ssize_t w = ::write(master, b.data() + off, b.size() - off);
      if (w <= 0) break;
      off += static_cast<std::size_t>(w);
    }
  };
  Flight f{node, ap, {}, {}};
  f.run(1.5, [&](std::int64_t now) {
    std::array<std::uint8_t, 4096> buf;
    while (true) {
      const ssize_t n = ::read(master, buf.data(), buf.size());
      if (n <= 0) break;
      ap.receive(buf.data(), static_cast<std::size_t>(n), now, false);  // a byte stream
    }
  });
  expectBridged(f, ap);
  EXPECT_FALSE(node.link().datagrams());
  EXPECT_EQ(ap.parser().counters().bad_crc, 0);
  EXPECT_EQ(ap.parser().counters().garbage_bytes, 0);
  ::close(master);
}

TEST(MavlinkLink, AddressesAreParsedOrRefusedWithTheForms) {
  const LinkAddress u = parseLinkAddress("udp://127.0.0.1:14580");
  EXPECT_EQ(u.kind, LinkAddress::Kind::kUdpOut);
  EXPECT_EQ(u.host, "127.0.0.1");
  EXPECT_EQ(u.port, 14580);
  const LinkAddress in = parseLinkAddress("udpin://:14540");
  EXPECT_EQ(in.kind, LinkAddress::Kind::kUdpIn);
  EXPECT_TRUE(in.host.empty());
  const LinkAddress s = parseLinkAddress("serial:/dev/ttyACM0:921600");
  EXPECT_EQ(s.kind, LinkAddress::Kind::kSerial);
  EXPECT_EQ(s.device, "/dev/ttyACM0");
  EXPECT_EQ(s.baud, 921600);
  for (const char* bad : {"udp://:14540", "udp://host", "udpin://:0", "udpin://:70000",
                          "serial:/dev/ttyACM0", "serial:/dev/ttyACM0:12345", "tcp://x:1", ""}) {
    EXPECT_THROW(parseLinkAddress(bad), std::invalid_argument) << bad;
  }
}

}  // namespace
}  // namespace pcvpc::mavlink
