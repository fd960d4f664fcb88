// The MAVLink 2 codec against hand-worked oracles: the CRC catalogue's check value, HEARTBEAT's
// CRC_EXTRA worked out from its XML, wire layouts worked out from the serialisation rules, and
// frames written byte by byte. node-mavlink checks every message's CRC_EXTRA and layout
// (mavlink.node_mavlink).
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <string>
#include <tuple>
#include <vector>

#include "message_values.hpp"
#include "pcvpc/mavlink/codec.hpp"
#include "pcvpc/mavlink/crc.hpp"
#include "pcvpc/mavlink/parser.hpp"

namespace pcvpc::mavlink {
namespace {

using Bytes = std::vector<std::uint8_t>;

struct Collect : FrameParser::Sink {
  std::vector<Frame> frames;
  void onFrame(const Frame& f) override { frames.push_back(f); }
};

template <class M>
Bytes frameOf(const M& m, FrameWriter& w) {
  Bytes b(kMaxFrameLength);
  b.resize(static_cast<std::size_t>(w.write(m, b.data())));
  return b;
}

TEST(MavlinkCrc, MatchesTheCrcCatalogueCheckValue) {
  // CRC-16/MCRF4XX: the checksum of "123456789" is 0x6F91 (poly 0x1021 reflected, init 0xFFFF,
  // no final XOR).
  EXPECT_EQ(crcAccumulate(std::string_view("123456789")), 0x6F91);
}

TEST(MavlinkCrcExtra, HeartbeatIsFiftyAsWorkedOutFromItsXml) {
  // minimal.xml: type, autopilot, base_mode (uint8_t), custom_mode (uint32_t), system_status,
  // mavlink_version (uint8_t_mavlink_version, hashed as uint8_t). Wire order by size: the
  // uint32_t first, then the five uint8_t in XML order. The hashed text:
  const std::string hashed =
      "HEARTBEAT "
      "uint32_t custom_mode "
      "uint8_t type uint8_t autopilot uint8_t base_mode uint8_t system_status "
      "uint8_t mavlink_version ";
  const std::uint16_t crc = crcAccumulate(hashed);
  EXPECT_EQ(crc, 0x2C1E);
  EXPECT_EQ((crc & 0xFF) ^ (crc >> 8), 0x1E ^ 0x2C);
  EXPECT_EQ(0x1E ^ 0x2C, 50);
  const MessageInfo& info = describe<Heartbeat>();
  EXPECT_EQ(info.crc_extra, 50);
  EXPECT_EQ(info.id, 0u);
  EXPECT_EQ(info.max_length, 9);
}

TEST(MavlinkLayout, SetAttitudeTargetWireOrderAsWorkedOut) {
  // Base fields by element size (stable): time_boot_ms (4), q[4] (float), the three rates and
  // thrust (4 each), then target_system, target_component, type_mask (1 each); the extension
  // thrust_body[3] after them.
  const MessageInfo& info = describe<SetAttitudeTarget>();
  std::vector<std::pair<std::string, int>> offsets;
  for (const int i : info.wire_order) {
    offsets.emplace_back(info.fields[static_cast<std::size_t>(i)].name,
                         info.fields[static_cast<std::size_t>(i)].wire_offset);
  }
  const std::vector<std::pair<std::string, int>> expected = {
      {"time_boot_ms", 0},   {"q", 4},           {"body_roll_rate", 20}, {"body_pitch_rate", 24},
      {"body_yaw_rate", 28}, {"thrust", 32},     {"target_system", 36},  {"target_component", 37},
      {"type_mask", 38},     {"thrust_body", 39}};
  EXPECT_EQ(offsets, expected);
  EXPECT_EQ(info.base_length, 39);
  EXPECT_EQ(info.max_length, 51);
}

TEST(MavlinkLayout, OdometryPutsItsArraysBySizeAndItsExtensionsLast) {
  // time_usec (8); x y z q[4] vx vy vz rates pose_covariance[21] velocity_covariance[21]
  // (floats, XML order); frame_id, child_frame_id (1); extensions reset_counter, estimator_type,
  // quality.
  const MessageInfo& info = describe<Odometry>();
  auto off = [&](const std::string& name) {
    for (const FieldDef& f : info.fields)
      if (f.name == name) return f.wire_offset;
    return -1;
  };
  EXPECT_EQ(off("time_usec"), 0);
  EXPECT_EQ(off("x"), 8);
  EXPECT_EQ(off("q"), 20);
  EXPECT_EQ(off("vx"), 36);
  EXPECT_EQ(off("yawspeed"), 56);
  EXPECT_EQ(off("pose_covariance"), 60);
  EXPECT_EQ(off("velocity_covariance"), 144);
  EXPECT_EQ(off("frame_id"), 228);
  EXPECT_EQ(off("child_frame_id"), 229);
  EXPECT_EQ(off("reset_counter"), 230);
  EXPECT_EQ(off("estimator_type"), 231);
  EXPECT_EQ(off("quality"), 232);
  EXPECT_EQ(info.base_length, 230);
  EXPECT_EQ(info.max_length, 233);
}

TEST(MavlinkFrame, HeartbeatFrameByteByByte) {
  // HEARTBEAT{type 18, autopilot 8, base_mode 0, custom_mode 0x01020304, system_status 4,
  // mavlink_version 3} from system 1, component 191, sequence 0: payload in wire order
  // 04 03 02 01 | 12 08 00 04 03 (nothing to truncate: the last byte is 3).
  Heartbeat hb;
  hb.type = 18;
  hb.autopilot = 8;
  hb.base_mode = 0;
  hb.custom_mode = 0x01020304;
  hb.system_status = 4;
  FrameWriter w(1, 191);
  const Bytes f = frameOf(hb, w);
  const Bytes head = {0xFD, 9,    0,    0,    0,    1,    191,  0,    0,   0,
                      0x04, 0x03, 0x02, 0x01, 0x12, 0x08, 0x00, 0x04, 0x03};
  ASSERT_EQ(f.size(), head.size() + 2);
  EXPECT_EQ(Bytes(f.begin(), f.begin() + static_cast<long>(head.size())), head);
  // The checksum: CRC over bytes 1..18, then CRC_EXTRA 50, little-endian.
  const std::uint16_t crc = crcAccumulate(50, crcAccumulate(f.data() + 1, head.size() - 1));
  EXPECT_EQ(f[head.size()], crc & 0xFF);
  EXPECT_EQ(f[head.size() + 1], crc >> 8);
}

TEST(MavlinkFrame, TrailingZerosAreTruncatedButNeverTheFirstByte) {
  FrameWriter w(1, 191);
  SetAttitudeTarget sp;  // thrust_body (the extension) zero: the payload ends at type_mask
  sp.time_boot_ms = 7;
  sp.type_mask = attitude_target_typemask::kAttitudeIgnore;
  sp.thrust = 0.5F;
  EXPECT_EQ(frameOf(sp, w)[1], 39);
  sp.type_mask = 0;  // now target_component, target_system and type_mask are zero too
  EXPECT_EQ(frameOf(sp, w)[1], 36);
  sp.thrust_body = {0.0F, 0.25F, 0.0F};  // an extension set: sent up to its last non-zero byte
  EXPECT_EQ(frameOf(sp, w)[1], 47);
  // All zero: one byte stays.
  const Heartbeat zero{0, 0, 0, 0, 0, 0};
  const Bytes z = frameOf(zero, w);
  EXPECT_EQ(z[1], 1);
  EXPECT_EQ(z.size(), 13u);
  // Decoding any of them gives back what was sent.
  Collect c;
  FrameParser p;
  for (const auto& b : {frameOf(sp, w), z}) p.push(b.data(), b.size(), c);
  ASSERT_EQ(c.frames.size(), 2u);
  std::string diff;
  EXPECT_TRUE(test::sameFields(decodePayload<SetAttitudeTarget>(c.frames[0]), sp, &diff)) << diff;
  EXPECT_TRUE(test::sameFields(decodePayload<Heartbeat>(c.frames[1]), zero, &diff)) << diff;
}

/// Every message round-trips field for field through a frame, with random values, with its
/// extensions zero (the payload truncated before them) and from a sender that writes no
/// extensions at all (a MAVLink 1-era payload of base_length bytes: they read as zero).
template <class M>
void roundTrips(std::uint32_t seed) {
  const MessageInfo& info = describe<M>();
  FrameWriter w(42, 7);
  Collect c;
  FrameParser parser;
  for (int k = 0; k < 20; ++k) {
    M m{};
    test::Filler fill(seed + static_cast<std::uint32_t>(k), k % 3 == 0 ? 5 : 0);
    M::fields(m, fill);
    M no_ext = m;
    test::ZeroExtensions zero;
    M::fields(no_ext, zero);
    for (const M& sent : {m, no_ext}) {
      const Bytes b = frameOf(sent, w);
      parser.push(b.data(), b.size(), c);
      ASSERT_FALSE(c.frames.empty()) << info.name;
      const Frame f = c.frames.back();
      EXPECT_EQ(f.header.msgid, M::kId);
      EXPECT_EQ(f.header.sysid, 42);
      EXPECT_EQ(f.header.compid, 7);
      EXPECT_LE(f.header.len, info.max_length);
      std::string diff;
      EXPECT_TRUE(test::sameFields(decodePayload<M>(f), sent, &diff)) << info.name << "." << diff;
    }
    // Written without extensions: base_length bytes, checksum over those.
    std::array<std::uint8_t, kMaxPayloadLength> payload;
    encodePayload(m, payload.data());
    Bytes old(kMaxFrameLength);
    old.resize(static_cast<std::size_t>(
        w.writePayload(M::kId, info.crc_extra, payload.data(), info.base_length, old.data())));
    parser.push(old.data(), old.size(), c);
    std::string diff;
    EXPECT_TRUE(test::sameFields(decodePayload<M>(c.frames.back()), no_ext, &diff))
        << info.name << "." << diff;
  }
  EXPECT_EQ(parser.counters().bad_crc, 0);
  EXPECT_EQ(parser.counters().garbage_bytes, 0);
}

template <class... M>
void allRoundTrip(std::tuple<M...>*) {
  std::uint32_t seed = 1;
  (roundTrips<M>(seed += 100), ...);
}

TEST(MavlinkFrame, EveryMessageRoundTripsWithAndWithoutItsExtensions) {
  allRoundTrip(static_cast<KnownMessages*>(nullptr));
}

TEST(MavlinkFrame, AShortPayloadIsZeroExtendedAndALongerOneKeepsItsKnownFields) {
  // HIGHRES_IMU cut to its first 20 bytes by a sender (time_usec, xacc, yacc, half of zacc):
  // zacc is half its bytes, everything after reads zero.
  HighresImu m;
  m.time_usec = 123456789;
  m.xacc = 1.5F;
  m.yacc = -2.0F;
  m.zacc = -9.81F;
  m.xgyro = 0.5F;
  std::array<std::uint8_t, kMaxPayloadLength> payload;
  encodePayload(m, payload.data());
  FrameWriter w(1, 1);
  Bytes b(kMaxFrameLength);
  b.resize(static_cast<std::size_t>(w.writePayload(
      HighresImu::kId, describe<HighresImu>().crc_extra, payload.data(), 18, b.data())));
  // COMMAND_ACK with two bytes beyond its description (a newer dialect's extension).
  CommandAck ack;
  ack.command = 400;
  ack.result = 0;
  ack.progress = 7;
  ack.result_param2 = -3;
  ack.target_system = 1;
  ack.target_component = 191;
  std::array<std::uint8_t, kMaxPayloadLength> ap;
  encodePayload(ack, ap.data());
  ap[10] = 0xAB;
  ap[11] = 0xCD;
  Bytes b2(kMaxFrameLength);
  b2.resize(static_cast<std::size_t>(
      w.writePayload(CommandAck::kId, describe<CommandAck>().crc_extra, ap.data(), 12, b2.data())));
  Collect c;
  FrameParser p;
  p.push(b.data(), b.size(), c);
  p.push(b2.data(), b2.size(), c);
  ASSERT_EQ(c.frames.size(), 2u);
  const HighresImu got = decodePayload<HighresImu>(c.frames[0]);
  EXPECT_EQ(got.time_usec, 123456789u);
  EXPECT_EQ(got.xacc, 1.5F);
  EXPECT_EQ(got.yacc, -2.0F);
  // zacc: its low two bytes arrived (-9.81f = 0xC11CF5C3 little-endian C3 F5 1C C1), the rest 0.
  std::uint32_t bits;
  std::memcpy(&bits, &got.zacc, 4);
  EXPECT_EQ(bits, 0x0000F5C3u);
  EXPECT_EQ(got.xgyro, 0.0F);
  const CommandAck a = decodePayload<CommandAck>(c.frames[1]);
  EXPECT_EQ(a.command, 400);
  EXPECT_EQ(a.progress, 7);
  EXPECT_EQ(a.result_param2, -3);
  EXPECT_EQ(a.target_component, 191);
  EXPECT_EQ(c.frames[1].header.len, 12);
}

TEST(MavlinkFrame, SequenceNumbersCountPerSenderAndWrap) {
  FrameWriter w(3, 4);
  Collect c;
  FrameParser p;
  for (int i = 0; i < 300; ++i) {
    Timesync t;
    t.ts1 = i + 1;
    const Bytes b = frameOf(t, w);
    p.push(b.data(), b.size(), c);
  }
  ASSERT_EQ(c.frames.size(), 300u);
  for (int i = 0; i < 300; ++i)
    EXPECT_EQ(c.frames[static_cast<std::size_t>(i)].header.seq, i % 256);
  EXPECT_EQ(w.nextSeq(), 300 % 256);
}

}  // namespace
}  // namespace pcvpc::mavlink
