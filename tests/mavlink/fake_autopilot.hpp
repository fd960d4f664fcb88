#pragma once
// A small PX4-like autopilot for the bridge's tests: it keeps its own boot clock, answers
// TIMESYNC requests, acknowledges COMMAND_LONG (arming and DO_SET_MODE change its HEARTBEAT as
// PX4's do), streams HEARTBEAT, HIGHRES_IMU and ATTITUDE_QUATERNION on request of the test, and
// records every frame the bridge sent. Bytes in and out only: the tests carry them in memory,
// over UDP on 127.0.0.1 or over a pty.
#include <cstdint>
#include <functional>
#include <map>
#include <vector>

#include "pcvpc/mavlink/codec.hpp"
#include "pcvpc/mavlink/messages.hpp"
#include "pcvpc/mavlink/parser.hpp"

namespace pcvpc::mavlink::test {

class FakeAutopilot : private FrameParser::Sink {
 public:
  using Bytes = std::vector<std::uint8_t>;
  /// `boot_offset_us`: stack time minus the autopilot's boot time (the offset TIMESYNC must find).
  explicit FakeAutopilot(std::int64_t boot_offset_us) : boot_offset_us_(boot_offset_us) {}

  /// Where its frames go (a socket, a pty, a test buffer).
  std::function<void(const Bytes&)> sendBytes;
  /// The result COMMAND_LONG gets (per command id; default accepted).
  std::map<std::uint16_t, std::uint8_t> ack_result;
  bool answer_commands = true;
  bool answer_timesync = true;

  bool armed = false;
  std::uint32_t custom_mode = 0;  // PX4: main << 16 | sub << 24

  /// The autopilot's boot clock at stack time `now_us`.
  std::int64_t bootUs(std::int64_t now_us) const { return now_us - boot_offset_us_; }

  /// Bytes from the bridge at stack time now_us (a datagram when `datagram`).
  void receive(const std::uint8_t* data, std::size_t n, std::int64_t now_us, bool datagram) {
    now_us_ = now_us;
    if (datagram) {
      parser_.pushDatagram(data, n, *this);
    } else {
      parser_.push(data, n, *this);
    }
  }

  void sendHeartbeat() {
    Heartbeat hb;
    hb.type = mav_type::kQuadrotor;
    hb.autopilot = mav_autopilot::kPx4;
    hb.base_mode = static_cast<std::uint8_t>(mav_mode_flag::kCustomModeEnabled |
                                             (armed ? mav_mode_flag::kSafetyArmed : 0));
    hb.custom_mode = custom_mode;
    hb.system_status = mav_state::kActive;
    send(hb);
  }
  /// A HIGHRES_IMU sampled at stack time now_us: accel and gyro in FRD.
  void sendImu(std::int64_t now_us, const float acc_frd[3], const float gyro_frd[3]) {
    HighresImu m;
    m.time_usec = static_cast<std::uint64_t>(bootUs(now_us));
    m.xacc = acc_frd[0];
    m.yacc = acc_frd[1];
    m.zacc = acc_frd[2];
    m.xgyro = gyro_frd[0];
    m.ygyro = gyro_frd[1];
    m.zgyro = gyro_frd[2];
    m.fields_updated = 0x3F;
    send(m);
  }
  /// ATTITUDE_QUATERNION: q_ned_frd (w, x, y, z) at stack time now_us.
  void sendAttitude(std::int64_t now_us, const float q[4]) {
    AttitudeQuaternion m;
    m.time_boot_ms = static_cast<std::uint32_t>(bootUs(now_us) / 1000);
    m.q1 = q[0];
    m.q2 = q[1];
    m.q3 = q[2];
    m.q4 = q[3];
    send(m);
  }
  template <class M>
  void send(const M& m) {
    Bytes b(kMaxFrameLength);
    b.resize(static_cast<std::size_t>(writer_.write(m, b.data())));
    if (sendBytes) sendBytes(b);
  }

  /// Every frame received from the bridge, in order.
  std::vector<Frame> frames;
  template <class M>
  std::vector<M> received() const {
    std::vector<M> out;
    for (const Frame& f : frames)
      if (f.header.msgid == M::kId) out.push_back(decodePayload<M>(f));
    return out;
  }
  const FrameParser& parser() const { return parser_; }

 private:
  void onFrame(const Frame& f) override {
    frames.push_back(f);
    if (f.header.msgid == Timesync::kId && answer_timesync) {
      const Timesync t = decodePayload<Timesync>(f);
      if (t.tc1 == 0) {
        Timesync r;
        r.tc1 = bootUs(now_us_) * 1000;
        r.ts1 = t.ts1;
        r.target_system = f.header.sysid;
        r.target_component = f.header.compid;
        send(r);
      }
    }
    if (f.header.msgid == CommandLong::kId && answer_commands) {
      const CommandLong c = decodePayload<CommandLong>(f);
      const auto it = ack_result.find(c.command);
      const std::uint8_t result = it == ack_result.end() ? mav_result::kAccepted : it->second;
      if (result == mav_result::kAccepted) {
        if (c.command == mav_cmd::kComponentArmDisarm) armed = c.param1 > 0.5F;
        if (c.command == mav_cmd::kDoSetMode) {
          custom_mode = (static_cast<std::uint32_t>(c.param2) << 16) |
                        (static_cast<std::uint32_t>(c.param3) << 24);
        }
      }
      CommandAck a;
      a.command = c.command;
      a.result = result;
      a.target_system = f.header.sysid;
      a.target_component = f.header.compid;
      send(a);
      sendHeartbeat();  // PX4 reports a changed state on its next heartbeat; here at once
    }
  }

  std::int64_t boot_offset_us_;
  std::int64_t now_us_ = 0;
  FrameWriter writer_{1, 1};
  FrameParser parser_;
};

}  // namespace pcvpc::mavlink::test
