#pragma once
/// @file
/// MAVLink 2 framing and payload coding.
///
/// Frame (all multi-byte values little-endian):
///
///     0     STX 0xFD
///     1     len          payload bytes on the wire (after truncation)
///     2     incompat_flags  0x01 = signed (13 signature bytes follow the checksum)
///     3     compat_flags
///     4     seq          per sender, wraps at 256
///     5     sysid        sender's system
///     6     compid       sender's component
///     7..9  msgid        24 bits
///     10..  payload[len]
///     then  checksum     CRC-16/MCRF4XX over bytes 1 .. 9+len, then CRC_EXTRA
///
/// Sending truncates the payload's trailing zero bytes (never its first byte); receiving
/// zero-extends a payload to the message's full length, so extension fields a sender left out
/// (or truncated) read as zero. A payload longer than the description (a newer dialect's
/// extensions) decodes the known fields and ignores the rest. The bridge never signs.

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "pcvpc/mavlink/message_def.hpp"
#include "pcvpc/mavlink/messages.hpp"

namespace pcvpc::mavlink {

inline constexpr std::uint8_t kStx = 0xFD;
inline constexpr int kHeaderLength = 10;     ///< STX to msgid [bytes]
inline constexpr int kChecksumLength = 2;    ///< [bytes]
inline constexpr int kSignatureLength = 13;  ///< link id, 48-bit timestamp, 48-bit signature
inline constexpr int kMaxPayloadLength = 255;
inline constexpr int kMaxFrameLength =
    kHeaderLength + kMaxPayloadLength + kChecksumLength + kSignatureLength;  // 280
inline constexpr std::uint8_t kIncompatSigned = 0x01;

/// The header of a received or written frame.
struct FrameHeader {
  std::uint8_t len = 0;
  std::uint8_t incompat_flags = 0;
  std::uint8_t compat_flags = 0;
  std::uint8_t seq = 0;
  std::uint8_t sysid = 0;
  std::uint8_t compid = 0;
  std::uint32_t msgid = 0;
};

/// A received frame whose checksum matched: payload[len..255) is zero (zero extension).
struct Frame {
  FrameHeader header;
  std::array<std::uint8_t, kMaxPayloadLength> payload{};
};

/// The description of a known message id; nullptr for ids the codec does not know.
const MessageInfo* findMessage(std::uint32_t msgid);

/// The payload length on the wire of a `max_length`-byte payload: trailing zero bytes removed,
/// the first byte always kept.
int truncatedLength(const std::uint8_t* payload, int max_length);

namespace detail {

template <class T>
void putLe(std::uint8_t* p, T v) {
  if constexpr (std::is_floating_point_v<T>) {
    using U = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>;
    U u;
    std::memcpy(&u, &v, sizeof u);
    putLe(p, u);
  } else {
    using U = std::make_unsigned_t<T>;
    const U u = static_cast<U>(v);
    for (std::size_t i = 0; i < sizeof(T); ++i) p[i] = static_cast<std::uint8_t>(u >> (8 * i));
  }
}

template <class T>
T getLe(const std::uint8_t* p) {
  if constexpr (std::is_floating_point_v<T>) {
    using U = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>;
    const U u = getLe<U>(p);
    T v;
    std::memcpy(&v, &u, sizeof v);
    return v;
  } else {
    using U = std::make_unsigned_t<T>;
    U u = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) u = static_cast<U>(u | (U{p[i]} << (8 * i)));
    return static_cast<T>(u);
  }
}

/// Writes each field at its wire offset.
class Encoder {
 public:
  Encoder(const MessageInfo& info, std::uint8_t* payload) : info_(info), p_(payload) {}
  template <class T>
  void operator()(const char*, const T& v) {
    putLe(p_ + info_.fields[static_cast<std::size_t>(i_++)].wire_offset, v);
  }
  template <class T, std::size_t N>
  void operator()(const char*, const std::array<T, N>& a) {
    std::uint8_t* p = p_ + info_.fields[static_cast<std::size_t>(i_++)].wire_offset;
    for (std::size_t k = 0; k < N; ++k) putLe(p + k * sizeof(T), a[k]);
  }
  void extensions() {}

 private:
  const MessageInfo& info_;
  std::uint8_t* p_;
  int i_ = 0;
};

/// Reads each field from its wire offset of a zero-extended payload.
class Decoder {
 public:
  Decoder(const MessageInfo& info, const std::uint8_t* payload) : info_(info), p_(payload) {}
  template <class T>
  void operator()(const char*, T& v) {
    v = getLe<T>(p_ + info_.fields[static_cast<std::size_t>(i_++)].wire_offset);
  }
  template <class T, std::size_t N>
  void operator()(const char*, std::array<T, N>& a) {
    const std::uint8_t* p = p_ + info_.fields[static_cast<std::size_t>(i_++)].wire_offset;
    for (std::size_t k = 0; k < N; ++k) a[k] = getLe<T>(p + k * sizeof(T));
  }
  void extensions() {}

 private:
  const MessageInfo& info_;
  const std::uint8_t* p_;
  int i_ = 0;
};

}  // namespace detail

/// Serialises `m` into `payload` (kMaxPayloadLength bytes, zeroed here) and returns the
/// truncated length to send.
template <class M>
int encodePayload(const M& m, std::uint8_t* payload) {
  const MessageInfo& info = describe<M>();
  std::memset(payload, 0, kMaxPayloadLength);
  detail::Encoder e(info, payload);
  M::fields(m, e);
  return truncatedLength(payload, info.max_length);
}

/// The message in a received frame (its payload zero-extended). The caller checks the id.
template <class M>
M decodePayload(const Frame& f) {
  M m{};
  detail::Decoder d(describe<M>(), f.payload.data());
  M::fields(m, d);
  return m;
}

/// Writes frames of one sender (system, component) with its sequence numbers.
class FrameWriter {
 public:
  FrameWriter(std::uint8_t sysid, std::uint8_t compid) : sysid_(sysid), compid_(compid) {}

  /// Writes `m` as a frame into `out` (at least kMaxFrameLength bytes); returns its length.
  template <class M>
  int write(const M& m, std::uint8_t* out) {
    std::array<std::uint8_t, kMaxPayloadLength> payload;
    const int len = encodePayload(m, payload.data());
    return writePayload(M::kId, describe<M>().crc_extra, payload.data(), len, out);
  }
  /// A frame around an encoded payload of `len` bytes (1 … 255) of message `msgid`.
  int writePayload(std::uint32_t msgid, std::uint8_t crc_extra, const std::uint8_t* payload,
                   int len, std::uint8_t* out);

  std::uint8_t sysid() const { return sysid_; }
  std::uint8_t compid() const { return compid_; }
  /// The sequence number the next frame carries.
  std::uint8_t nextSeq() const { return seq_; }

 private:
  std::uint8_t sysid_, compid_;
  std::uint8_t seq_ = 0;
};

}  // namespace pcvpc::mavlink
