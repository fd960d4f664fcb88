#include "pcvpc/mavlink/parser.hpp"

#include <algorithm>
#include <cstring>

#include "pcvpc/mavlink/crc.hpp"

namespace pcvpc::mavlink {

void FrameParser::push(const std::uint8_t* data, std::size_t n, Sink& sink) {
  if (data == nullptr) return;
  counters_.bytes += static_cast<std::int64_t>(n);
  while (n > 0) {
    const std::size_t take = std::min(n, buf_.size() - len_);
    std::memcpy(buf_.data() + len_, data, take);
    len_ += take;
    data += take;
    n -= take;
    scan(sink, false);
  }
}

void FrameParser::pushDatagram(const std::uint8_t* data, std::size_t n, Sink& sink) {
  if (len_ > 0) {  // a stream's leftovers never join a datagram
    counters_.garbage_bytes += static_cast<std::int64_t>(len_);
    len_ = 0;
  }
  if (data == nullptr) return;
  counters_.bytes += static_cast<std::int64_t>(n);
  // A datagram longer than the buffer is taken in pieces; only the last piece ends it.
  while (n > 0) {
    const std::size_t take = std::min(n, buf_.size() - len_);
    std::memcpy(buf_.data() + len_, data, take);
    len_ += take;
    data += take;
    n -= take;
    scan(sink, n == 0);
  }
}

void FrameParser::scan(Sink& sink, bool end_of_datagram) {
  std::size_t pos = 0;
  bool cut_counted = false;
  while (pos < len_) {
    if (buf_[pos] != kStx) {
      ++counters_.garbage_bytes;
      ++pos;
      continue;
    }
    const std::size_t avail = len_ - pos;
    // A candidate the buffered bytes do not complete: on a stream the rest may still come; at
    // the end of a datagram it never will (one length error per datagram), and a real frame may
    // still start inside the bytes it claimed.
    const auto incomplete = [&]() {
      if (!end_of_datagram) return false;
      if (!cut_counted) ++counters_.length_errors;
      cut_counted = true;
      ++counters_.garbage_bytes;
      ++pos;
      return true;
    };
    if (avail < 3) {  // the flags decide what follows
      if (incomplete()) continue;
      break;
    }
    const std::uint8_t* p = buf_.data() + pos;
    const std::uint8_t incompat = p[2];
    if ((incompat & ~kIncompatSigned) != 0) {
      ++counters_.incompat_skipped;
      ++counters_.garbage_bytes;
      ++pos;
      continue;
    }
    if (avail < static_cast<std::size_t>(kHeaderLength)) {
      if (incomplete()) continue;
      break;
    }
    const int len = p[1];
    const bool is_signed = (incompat & kIncompatSigned) != 0;
    const std::size_t frame_length = static_cast<std::size_t>(
        kHeaderLength + len + kChecksumLength + (is_signed ? kSignatureLength : 0));
    if (avail < frame_length) {
      if (incomplete()) continue;
      break;  // wait for the rest
    }
    const std::uint32_t msgid =
        std::uint32_t{p[7]} | (std::uint32_t{p[8]} << 8) | (std::uint32_t{p[9]} << 16);
    const MessageInfo* info = findMessage(msgid);
    if (info == nullptr) {
      // Unchecked: trusted as a frame only when a start byte (or the datagram's end) follows.
      if (avail == frame_length) {
        if (!end_of_datagram) break;  // decide when the next byte comes
      } else if (p[frame_length] != kStx) {
        ++counters_.garbage_bytes;
        ++pos;
        continue;
      }
      ++counters_.unknown_id;
      counters_.skipped_bytes += static_cast<std::int64_t>(frame_length);
      pos += frame_length;
      continue;
    }
    std::uint16_t crc = crcAccumulate(p + 1, static_cast<std::size_t>(kHeaderLength - 1 + len));
    crc = crcAccumulate(info->crc_extra, crc);
    const std::uint16_t sent = static_cast<std::uint16_t>(
        std::uint16_t{p[kHeaderLength + len]} | (std::uint16_t{p[kHeaderLength + len + 1]} << 8));
    if (crc != sent) {
      ++counters_.bad_crc;
      ++counters_.garbage_bytes;
      ++pos;
      continue;
    }
    if (is_signed) {
      ++counters_.signed_skipped;
      counters_.skipped_bytes += static_cast<std::int64_t>(frame_length);
      pos += frame_length;
      continue;
    }
    frame_.header.len = p[1];
    frame_.header.incompat_flags = p[2];
    frame_.header.compat_flags = p[3];
    frame_.header.seq = p[4];
    frame_.header.sysid = p[5];
    frame_.header.compid = p[6];
    frame_.header.msgid = msgid;
    // Zero extension: the known fields beyond len read as zero; bytes beyond the description
    // (a newer dialect's extensions) are kept but no decoder reads them.
    std::memcpy(frame_.payload.data(), p + kHeaderLength, static_cast<std::size_t>(len));
    std::memset(frame_.payload.data() + len, 0,
                frame_.payload.size() - static_cast<std::size_t>(len));
    ++counters_.frames;
    pos += frame_length;
    sink.onFrame(frame_);
  }
  if (pos > 0) {
    std::memmove(buf_.data(), buf_.data() + pos, len_ - pos);
    len_ -= pos;
  }
}

}  // namespace pcvpc::mavlink
