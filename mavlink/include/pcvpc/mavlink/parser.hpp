#pragma once
/// @file
/// The streaming MAVLink 2 parser: bytes in any chunking (a serial port's reads, UDP datagrams),
/// checked frames out. It never reads outside its own buffer or the caller's bytes, holds at most
/// one unfinished frame (kMaxFrameLength bytes) between calls, and resynchronises on garbage.
///
/// Rules, at each start byte 0xFD:
/// - incompat_flags other than 0 or 0x01 (signed): not a frame the bridge understands; the start
///   byte is skipped (incompat_skipped) and the search goes on from the next byte.
/// - a known id (codec.hpp findMessage): the checksum with its CRC_EXTRA decides. A match is a
///   frame: handed over (frames), or skipped whole when signed (signed_skipped). A mismatch
///   (bad_crc) skips only the start byte, so a real frame inside the bytes it claimed is still
///   found.
/// - an unknown id: its checksum cannot be checked. The frame is skipped whole (unknown_id) when
///   the byte after it is a start byte or the end of the datagram, as in a healthy stream where
///   frames follow each other; otherwise the start byte was garbage and only it is skipped.
/// Bytes skipped outside frames are counted in garbage_bytes. In datagram mode (UDP) a frame cut
/// short by the end of its datagram is a length error; on a stream the parser waits for the rest.

#include <array>
#include <cstddef>
#include <cstdint>

#include "pcvpc/mavlink/codec.hpp"

namespace pcvpc::mavlink {

/// What the parser saw, every byte and frame counted once.
struct ParserCounters {
  std::int64_t bytes = 0;             ///< bytes pushed [bytes]
  std::int64_t frames = 0;            ///< valid frames of known ids handed over
  std::int64_t bad_crc = 0;           ///< known-id candidates whose checksum failed
  std::int64_t unknown_id = 0;        ///< frames of unknown ids skipped whole
  std::int64_t length_errors = 0;     ///< frames cut short by the end of a datagram
  std::int64_t signed_skipped = 0;    ///< valid signed frames skipped whole
  std::int64_t incompat_skipped = 0;  ///< start bytes followed by unknown incompat flags
  std::int64_t garbage_bytes = 0;     ///< bytes outside any frame [bytes]
  std::int64_t skipped_bytes = 0;     ///< bytes of the frames skipped whole [bytes]
  // Every byte pushed is a handed-over frame's, garbage, skipped or pending: nothing else.
};

class FrameParser {
 public:
  /// Receives each valid frame; the reference is valid during the call only.
  class Sink {
   public:
    virtual ~Sink() = default;
    virtual void onFrame(const Frame& frame) = 0;
  };

  /// Parses `n` bytes at `data` (a stream's next bytes).
  void push(const std::uint8_t* data, std::size_t n, Sink& sink);
  /// Parses one whole datagram: a frame it leaves unfinished is a length error, and nothing
  /// carries over into the next datagram.
  void pushDatagram(const std::uint8_t* data, std::size_t n, Sink& sink);

  const ParserCounters& counters() const { return counters_; }
  /// Bytes held for an unfinished frame [bytes].
  std::size_t pending() const { return len_; }

 private:
  /// Decides everything in buf_ it can; `end_of_datagram`: nothing follows the buffered bytes.
  void scan(Sink& sink, bool end_of_datagram);

  // Twice the longest frame: after a scan at most one unfinished frame (< kMaxFrameLength bytes)
  // remains, so every push appends at least kMaxFrameLength bytes before the next scan.
  std::array<std::uint8_t, 2 * kMaxFrameLength> buf_{};
  std::size_t len_ = 0;
  ParserCounters counters_;
  Frame frame_;
};

}  // namespace pcvpc::mavlink
