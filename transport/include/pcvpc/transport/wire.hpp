#pragma once
/// @file
/// Validation of an LCM payload's encoding *before* lcm-gen's decoder sees it.
///
/// Why: lcm-gen 1.3.1's C++ `decode` resizes arrays and copies strings from the packet's own
/// length fields before checking them against the buffer. A negative array count or a string
/// length of 0 or −1 throws (`std::length_error`), a huge count allocates gigabytes; the type
/// fingerprint stops none of it, since a forged packet can carry the right one. checkWire()
/// walks the encoding of each type (fingerprint, then the fields in .lcm order) with every
/// length field checked against the bytes that remain and every array size against the type's
/// maxima, without allocating. Only a payload it accepts is handed to `decode`.
///
/// Field layouts mirror `lcmtypes/pcvpc_*_t.lcm`; `tests/transport/wire_test.cpp` checks that
/// every valid encoding passes and consumes exactly what `decode` consumes, so a field added to a
/// type without updating its layout here fails the tests.

#include <cstdint>
#include <optional>

namespace pcvpc::transport {

/// Why checkWire() rejected a payload.
enum class WireError {
  kNone = 0,
  kDecode,  ///< wrong fingerprint, truncated in a fixed-size field, or trailing bytes
  kLength,  ///< a length field lies: negative, past the end of the payload, string without NUL
  kSize,    ///< sizes outside the type's maxima or inconsistent with each other
};

/// Per-type maxima of variable-size fields.
struct WireLimits {
  static constexpr std::int32_t kMaxImageSidePx = 4096;  ///< width and height [px]
  static constexpr std::int32_t kMaxHorizon = 1000;      ///< MPC_PLAN horizon, REFERENCE nodes - 1
  static constexpr std::int32_t kMaxStringBytes = 1024;  ///< any string, NUL included [bytes]
  static constexpr std::int32_t kMaxTagsPerFrame = 64;   ///< TAG tags[] entries
};

/// Checks `size` bytes at `data` as an encoded Msg (fingerprint included). Defined for every
/// pcvpc LCM type sent on a channel (detected_tag_t only travels inside tag_detection_t, whose
/// check walks it); never allocates, never reads outside [data, data + size).
template <class Msg>
WireError checkWire(const void* data, int size);

/// The utime of a pcvpc payload without decoding it: every pcvpc message starts with its int64
/// utime, right after the 8-byte fingerprint. nullopt when the payload is shorter than that.
std::optional<std::int64_t> peekUtime(const void* data, int size);

}  // namespace pcvpc::transport
