// The other side of a running pcvpc_mavlink process, for the multi-process test
// (process_test.sh): a fake autopilot on UDP 127.0.0.1:PORT and an LCM client of the stack.
//   mavlink_e2e_peer LCM_URL PORT FLIGHT_ID SECONDS
// For SECONDS it heartbeats, answers TIMESYNC and streams HIGHRES_IMU at 200 Hz; on LCM it
// publishes CONTROL of its flight (MODE_MPC, 1.2 g, rates) at 50 Hz and CONTROL of another
// flight (0.5 g) at 10 Hz, and listens to IMU, AUTOPILOT_STATUS and NODE_HEALTH. Then it checks
// what came through and prints one line per check; exit 0 when all pass.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>
#include <lcm/lcm-cpp.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "fake_autopilot.hpp"
#include "pcvpc/autopilot_status_t.hpp"
#include "pcvpc/control_cmd_t.hpp"
#include "pcvpc/imu_t.hpp"
#include "pcvpc/mavlink/bridge.hpp"
#include "pcvpc/node_health_t.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"

namespace {

using namespace pcvpc;
using namespace pcvpc::mavlink;

std::int64_t realtimeUs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return std::int64_t{ts.tv_sec} * 1000000 + ts.tv_nsec / 1000;
}

struct Bus {
  std::int64_t flight = 0;
  int imus = 0, imus_of_flight = 0, imus_in_b = 0;
  std::vector<autopilot_status_t> status;
  std::vector<node_health_t> health;
  transport::InputCounters c;
  void onImu(const lcm::ReceiveBuffer* r, const std::string&) {
    const auto m = transport::decodeChecked<imu_t>(r->data, static_cast<int>(r->data_size),
                                                   transport::kNoReceiverClock, &c);
    if (!m) return;
    ++imus;
    imus_of_flight += m->flight_id == flight;
    imus_in_b += std::fabs(m->accel[2] - 9.81) < 1e-5 && std::fabs(m->accel[1] + 0.25) < 1e-6 &&
                 std::fabs(m->gyro[2] - 0.25) < 1e-6;
  }
  void onStatus(const lcm::ReceiveBuffer* r, const std::string&) {
    if (const auto m = transport::decodeChecked<autopilot_status_t>(
            r->data, static_cast<int>(r->data_size), transport::kNoReceiverClock, &c)) {
      status.push_back(*m);
    }
  }
  void onHealth(const lcm::ReceiveBuffer* r, const std::string&) {
    if (const auto m = transport::decodeChecked<node_health_t>(
            r->data, static_cast<int>(r->data_size), transport::kNoReceiverClock, &c)) {
      if (m->node == "mavlink") health.push_back(*m);
    }
  }
};

int failures = 0;
void check(bool ok, const std::string& what) {
  std::printf("%s: %s\n", ok ? "ok  " : "FAIL", what.c_str());
  failures += ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: mavlink_e2e_peer LCM_URL PORT FLIGHT_ID SECONDS\n");
    return 2;
  }
  const int port = std::atoi(argv[2]);
  const std::int64_t flight = std::atoll(argv[3]);
  const double seconds = std::atof(argv[4]);
  lcm::LCM lcm(argv[1]);
  if (!lcm.good()) {
    std::fprintf(stderr, "mavlink_e2e_peer: cannot open LCM at %s\n", argv[1]);
    return 1;
  }
  Bus bus;
  bus.flight = flight;
  lcm.subscribe("^IMU$", &Bus::onImu, &bus);
  lcm.subscribe("^AUTOPILOT_STATUS$", &Bus::onStatus, &bus);
  lcm.subscribe("^NODE_HEALTH$", &Bus::onHealth, &bus);

  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    std::perror("mavlink_e2e_peer: bind");
    return 1;
  }
  test::FakeAutopilot ap(realtimeUs() - 60000000);
  sockaddr_in bridge{};
  bool bridge_known = false;
  ap.sendBytes = [&](const std::vector<std::uint8_t>& b) {
    if (bridge_known) {
      ::sendto(fd, b.data(), b.size(), 0, reinterpret_cast<const sockaddr*>(&bridge),
               sizeof bridge);
    }
  };
  const float acc[3] = {0.5F, 0.25F, -9.81F};
  const float gyro[3] = {0.125F, 0.0625F, -0.25F};
  const std::int64_t t0 = realtimeUs();
  std::int64_t next_hb = t0, next_imu = t0, next_ctl = t0, next_foreign = t0;
  int controls = 0;
  while (realtimeUs() - t0 < static_cast<std::int64_t>(seconds * 1e6)) {
    const std::int64_t now = realtimeUs();
    std::array<std::uint8_t, 2048> buf;
    while (true) {
      sockaddr_in from{};
      socklen_t len = sizeof from;
      const ssize_t n =
          ::recvfrom(fd, buf.data(), buf.size(), 0, reinterpret_cast<sockaddr*>(&from), &len);
      if (n <= 0) break;
      bridge = from;
      bridge_known = true;
      ap.receive(buf.data(), static_cast<std::size_t>(n), now, true);
    }
    if (now >= next_hb) {
      ap.sendHeartbeat();
      next_hb += 1000000;
    }
    if (now >= next_imu) {
      ap.sendImu(now, acc, gyro);
      next_imu += 5000;
    }
    if (now >= next_ctl) {
      control_cmd_t c{};
      c.utime = now;
      c.flight_id = flight;
      c.thrust = 1.2 * 9.81;
      c.omega_b[0] = 0.25;
      c.omega_b[1] = -0.5;
      c.omega_b[2] = 1.0;
      c.mode = control_cmd_t::MODE_MPC;
      lcm.publish(transport::kControl, &c);
      ++controls;
      next_ctl += 20000;
    }
    if (now >= next_foreign) {  // another stack on the same bus: never flown
      control_cmd_t c{};
      c.utime = now;
      c.flight_id = flight + 1;
      c.thrust = 0.5 * 9.81;
      c.mode = control_cmd_t::MODE_MPC;
      lcm.publish(transport::kControl, &c);
      next_foreign += 100000;
    }
    lcm.handleTimeout(1);
  }

  const auto sp = ap.received<SetAttitudeTarget>();
  int right = 0, foreign = 0;
  for (const auto& s : sp) {
    right += s.thrust == 0.6F && s.body_roll_rate == 0.25F && s.body_pitch_rate == 0.5F &&
             s.body_yaw_rate == -1.0F;
    foreign += std::fabs(s.thrust - 0.25F) < 1e-6F;
  }
  int arm_or_mode = 0;
  for (const auto& c : ap.received<CommandLong>()) {
    arm_or_mode += c.command == mav_cmd::kComponentArmDisarm || c.command == mav_cmd::kDoSetMode;
  }
  check(sp.size() > 20 && right == static_cast<int>(sp.size()),
        std::to_string(sp.size()) + " SET_ATTITUDE_TARGET for " + std::to_string(controls) +
            " CONTROL, " + std::to_string(right) +
            " with thrust 0.6 and FRD rates (0.25, 0.5, -1)");
  check(foreign == 0, "another flight's CONTROL never reached the autopilot");
  check(arm_or_mode == 0, "no arming or mode command without --arm");
  check(bus.imus > 100 && bus.imus_of_flight == bus.imus && bus.imus_in_b == bus.imus,
        std::to_string(bus.imus) + " IMU on LCM, " + std::to_string(bus.imus_of_flight) +
            " stamped with flight " + std::to_string(flight) + ", " +
            std::to_string(bus.imus_in_b) + " in B");
  const bool have_status = !bus.status.empty();
  check(have_status && bus.status.back().link_alive && bus.status.back().timesync_valid &&
            bus.status.back().flight_id == flight,
        std::to_string(bus.status.size()) + " AUTOPILOT_STATUS, last: link alive and time sync " +
            "valid, of this flight");
  const bool have_health = !bus.health.empty();
  check(have_health && bus.health.back().received > 0 && bus.health.back().dropped_foreign > 0,
        "NODE_HEALTH of mavlink: received " +
            std::to_string(have_health ? bus.health.back().received : -1) + ", dropped_foreign " +
            std::to_string(have_health ? bus.health.back().dropped_foreign : -1));
  check(bus.c.dropped() == 0, "every message of the bridge passed the checked decode");
  std::printf("%s\n", failures == 0 ? "all checks passed" : "checks FAILED");
  ::close(fd);
  return failures == 0 ? 0 : 1;
}
