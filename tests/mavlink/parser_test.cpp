// The streaming parser: it finds every frame in a stream of garbage and corrupted frames, counts
// each corrupted frame once as a bad CRC, skips signed, unknown and unsupported frames whole or
// by their start byte as its rules say, and in datagram mode counts frames cut short.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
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

/// A random valid frame of a random known message; its seq byte tags it (the caller's index).
Bytes randomFrame(std::mt19937& rng, FrameWriter& w) {
  Bytes b(kMaxFrameLength);
  test::Filler fill(static_cast<std::uint32_t>(rng()));
  int n = 0;
  switch (rng() % 5) {
    case 0: {
      HighresImu m;
      HighresImu::fields(m, fill);
      n = w.write(m, b.data());
      break;
    }
    case 1: {
      AttitudeQuaternion m;
      AttitudeQuaternion::fields(m, fill);
      n = w.write(m, b.data());
      break;
    }
    case 2: {
      Heartbeat m;
      Heartbeat::fields(m, fill);
      n = w.write(m, b.data());
      break;
    }
    case 3: {
      Odometry m;
      Odometry::fields(m, fill);
      n = w.write(m, b.data());
      break;
    }
    default: {
      Statustext m;
      Statustext::fields(m, fill);
      n = w.write(m, b.data());
      break;
    }
  }
  b.resize(static_cast<std::size_t>(n));
  return b;
}

bool hasStxAfterFirst(const Bytes& b) { return std::find(b.begin() + 1, b.end(), kStx) != b.end(); }

/// Pushes `stream` in random chunks of 1..300 bytes.
void pushChunked(FrameParser& p, const Bytes& stream, std::mt19937& rng, Collect& c) {
  std::size_t pos = 0;
  while (pos < stream.size()) {
    const std::size_t n = std::min<std::size_t>(1 + rng() % 300, stream.size() - pos);
    p.push(stream.data() + pos, n, c);
    pos += n;
  }
}

TEST(MavlinkParser, ResynchronisesOverGarbageAndCountsEachCorruptedFrameOnce) {
  // Frames and garbage with no 0xFD inside them (the start byte excepted), so that every count
  // is known exactly: each corrupted frame is one bad CRC and all of its bytes are garbage.
  std::mt19937 rng(11);
  FrameWriter w(1, 1);
  Bytes stream;
  std::vector<Bytes> sent;
  int corrupted = 0;
  std::int64_t garbage = 0;
  while (sent.size() < 600) {
    Bytes f = randomFrame(rng, w);
    if (hasStxAfterFirst(f)) continue;
    const int g = static_cast<int>(rng() % 41);
    for (int i = 0; i < g; ++i) {
      std::uint8_t x;
      do x = static_cast<std::uint8_t>(rng());
      while (x == kStx);
      stream.push_back(x);
    }
    garbage += g;
    if (rng() % 7 == 0) {
      // One payload or checksum byte flipped to another byte that is not a start byte.
      const std::size_t at = kHeaderLength + rng() % (f.size() - kHeaderLength);
      std::uint8_t flip = static_cast<std::uint8_t>(1 + rng() % 255);
      while ((f[at] ^ flip) == kStx) flip = static_cast<std::uint8_t>(flip + 1);
      f[at] ^= flip;
      ++corrupted;
      garbage += static_cast<std::int64_t>(f.size());
    } else {
      sent.push_back(f);
    }
    stream.insert(stream.end(), f.begin(), f.end());
  }
  Collect c;
  FrameParser p;
  pushChunked(p, stream, rng, c);
  const ParserCounters& k = p.counters();
  ASSERT_EQ(c.frames.size(), sent.size());
  for (std::size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(c.frames[i].header.seq, sent[i][4]) << i;
    EXPECT_EQ(c.frames[i].header.msgid, sent[i][7] | (sent[i][8] << 8) | (sent[i][9] << 16));
  }
  EXPECT_GT(corrupted, 50);
  EXPECT_EQ(k.bad_crc, corrupted);
  EXPECT_EQ(k.frames, static_cast<std::int64_t>(sent.size()));
  EXPECT_EQ(k.garbage_bytes, garbage);
  EXPECT_EQ(k.bytes, static_cast<std::int64_t>(stream.size()));
  EXPECT_EQ(k.unknown_id + k.length_errors + k.signed_skipped + k.incompat_skipped, 0);
  EXPECT_EQ(p.pending(), 0u);
}

TEST(MavlinkParser, FindsEveryFrameInUnrestrictedRandomGarbage) {
  // Garbage of any byte, start bytes included, frames of any content, 1-byte to 300-byte
  // chunks: every valid frame comes out, and every byte is a frame's or counted garbage.
  std::mt19937 rng(23);
  FrameWriter w(1, 1);
  Bytes stream;
  std::vector<Bytes> sent;
  for (int i = 0; i < 2000; ++i) {
    const int g = static_cast<int>(rng() % 64);
    for (int k = 0; k < g; ++k) stream.push_back(static_cast<std::uint8_t>(rng()));
    sent.push_back(randomFrame(rng, w));
    stream.insert(stream.end(), sent.back().begin(), sent.back().end());
  }
  Collect c;
  FrameParser p;
  pushChunked(p, stream, rng, c);
  ASSERT_EQ(c.frames.size(), sent.size());
  std::int64_t frame_bytes = 0;
  for (std::size_t i = 0; i < sent.size(); ++i) {
    frame_bytes += static_cast<std::int64_t>(sent[i].size());
    ASSERT_EQ(c.frames[i].header.seq, sent[i][4]) << i;
    ASSERT_EQ(c.frames[i].header.len, sent[i][1]) << i;
    ASSERT_TRUE(std::equal(c.frames[i].payload.begin(), c.frames[i].payload.begin() + sent[i][1],
                           sent[i].begin() + kHeaderLength));
  }
  const ParserCounters& k = p.counters();
  EXPECT_GT(k.bad_crc + k.incompat_skipped, 0);  // the garbage did hold start bytes
  EXPECT_EQ(k.garbage_bytes + k.skipped_bytes + frame_bytes,
            static_cast<std::int64_t>(stream.size()));
}

TEST(MavlinkParser, ByteByByteAFrameWaitsInsideItsBuffer) {
  std::mt19937 rng(5);
  FrameWriter w(1, 1);
  const Bytes f = randomFrame(rng, w);
  Collect c;
  FrameParser p;
  for (std::size_t i = 0; i + 1 < f.size(); ++i) {
    p.push(&f[i], 1, c);
    EXPECT_TRUE(c.frames.empty());
    EXPECT_EQ(p.pending(), i + 1);
  }
  p.push(&f.back(), 1, c);
  EXPECT_EQ(c.frames.size(), 1u);
  EXPECT_EQ(p.pending(), 0u);
  // A start byte claiming the longest frame holds at most one frame's bytes.
  const Bytes claim = {kStx, 255, 0, 0, 0, 1, 1, 0x34, 0x12, 0};
  p.push(claim.data(), claim.size(), c);
  EXPECT_EQ(p.pending(), claim.size());
  EXPECT_LE(p.pending(), static_cast<std::size_t>(kMaxFrameLength));
}

/// `f` with incompat_flags set and the checksum recomputed (CRC_EXTRA of its id).
Bytes withFlags(Bytes f, std::uint8_t flags) {
  f[2] = flags;
  const std::uint32_t id = f[7] | (f[8] << 8) | (f[9] << 16);
  const int len = f[1];
  const std::uint16_t crc = crcAccumulate(
      findMessage(id)->crc_extra, crcAccumulate(f.data() + 1, static_cast<std::size_t>(9 + len)));
  f[static_cast<std::size_t>(kHeaderLength + len)] = static_cast<std::uint8_t>(crc & 0xFF);
  f[static_cast<std::size_t>(kHeaderLength + len + 1)] = static_cast<std::uint8_t>(crc >> 8);
  return f;
}

TEST(MavlinkParser, SkipsSignedFramesWholeAndUnknownFlagsByTheirStartByte) {
  FrameWriter w(1, 1);
  Heartbeat hb;
  hb.type = 2;
  Bytes good(kMaxFrameLength);
  good.resize(static_cast<std::size_t>(w.write(hb, good.data())));
  // Signed: valid checksum, then 13 signature bytes that hold start bytes.
  Bytes signed_frame = withFlags(good, kIncompatSigned);
  const Bytes signature = {1, kStx, kStx, 0, 0, 0, 0, kStx, 9, 9, 9, 9, 9};
  signed_frame.insert(signed_frame.end(), signature.begin(), signature.end());
  const Bytes unknown_flags = withFlags(good, 0x02);
  Bytes stream = signed_frame;
  stream.insert(stream.end(), good.begin(), good.end());
  stream.insert(stream.end(), unknown_flags.begin(), unknown_flags.end());
  stream.insert(stream.end(), good.begin(), good.end());
  Collect c;
  FrameParser p;
  p.push(stream.data(), stream.size(), c);
  EXPECT_EQ(c.frames.size(), 2u);
  EXPECT_EQ(p.counters().signed_skipped, 1);
  EXPECT_EQ(p.counters().incompat_skipped, 1);
  // The unknown-flags frame's other bytes are garbage; none of the signature's start bytes was
  // taken for a frame.
  EXPECT_EQ(p.counters().garbage_bytes, static_cast<std::int64_t>(unknown_flags.size()));
  EXPECT_EQ(p.counters().bad_crc, 0);
}

TEST(MavlinkParser, AnUnknownIdIsSkippedWholeWhenAFrameFollowsIt) {
  FrameWriter w(1, 1);
  Heartbeat hb;
  hb.type = 2;
  Bytes good(kMaxFrameLength);
  good.resize(static_cast<std::size_t>(w.write(hb, good.data())));
  // Message 9999 (not known): a payload holding a heartbeat's bytes verbatim. Skipped whole, the
  // embedded copy is not delivered; the heartbeat after it is.
  Bytes unknown(kMaxFrameLength);
  unknown.resize(static_cast<std::size_t>(
      w.writePayload(9999, 0x55, good.data(), static_cast<int>(good.size()), unknown.data())));
  Bytes stream = unknown;
  stream.insert(stream.end(), good.begin(), good.end());
  Collect c;
  FrameParser p;
  p.push(stream.data(), stream.size(), c);
  ASSERT_EQ(c.frames.size(), 1u);
  EXPECT_EQ(p.counters().unknown_id, 1);
  EXPECT_EQ(p.counters().skipped_bytes, static_cast<std::int64_t>(unknown.size()));
  EXPECT_EQ(p.counters().garbage_bytes, 0);
  // Followed by garbage instead: its start byte was not a frame's, and the copy inside is found.
  Bytes stream2 = unknown;
  stream2.push_back(0x00);
  stream2.insert(stream2.end(), good.begin(), good.end());
  Collect c2;
  FrameParser p2;
  p2.push(stream2.data(), stream2.size(), c2);
  EXPECT_EQ(c2.frames.size(), 2u);
  EXPECT_EQ(p2.counters().unknown_id, 0);
}

TEST(MavlinkParser, DatagramsCountFramesCutShortAndFindFramesAfterAFalseStart) {
  FrameWriter w(1, 1);
  Heartbeat hb;
  hb.type = 2;
  Bytes good(kMaxFrameLength);
  good.resize(static_cast<std::size_t>(w.write(hb, good.data())));
  Collect c;
  FrameParser p;
  // A frame cut short by its datagram's end.
  p.pushDatagram(good.data(), good.size() - 3, c);
  EXPECT_EQ(p.counters().length_errors, 1);
  EXPECT_EQ(p.pending(), 0u);
  // The next datagram starts clean.
  p.pushDatagram(good.data(), good.size(), c);
  EXPECT_EQ(c.frames.size(), 1u);
  // A false start byte claiming 200 bytes, then a real frame, in one datagram.
  Bytes d = {kStx, 200, 0, 0, 0, 1, 1, 0, 0, 0};
  d.insert(d.end(), good.begin(), good.end());
  p.pushDatagram(d.data(), d.size(), c);
  EXPECT_EQ(c.frames.size(), 2u);
  EXPECT_EQ(p.counters().length_errors, 2);
  EXPECT_EQ(p.pending(), 0u);
}

}  // namespace
}  // namespace pcvpc::mavlink
