#pragma once
/// @file
/// Time arithmetic on untrusted stamps: int64 sums and differences that clamp to the int64 range
/// instead of overflowing (a message stamped INT64_MAX or −1 must not wrap a node's clock or wait).

#include <cstdint>
#include <limits>

namespace pcvpc::transport {

/// a + b, clamped to the int64 range.
inline std::int64_t addSaturating(std::int64_t a, std::int64_t b) {
  std::int64_t r = 0;
  if (!__builtin_add_overflow(a, b, &r)) return r;
  return b > 0 ? std::numeric_limits<std::int64_t>::max() : std::numeric_limits<std::int64_t>::min();
}

/// a − b, clamped to the int64 range.
inline std::int64_t subSaturating(std::int64_t a, std::int64_t b) {
  std::int64_t r = 0;
  if (!__builtin_sub_overflow(a, b, &r)) return r;
  return b < 0 ? std::numeric_limits<std::int64_t>::max() : std::numeric_limits<std::int64_t>::min();
}

}  // namespace pcvpc::transport
