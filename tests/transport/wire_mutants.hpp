#pragma once
// Length-lying mutants of LCM encodings, shared by the wire tests, the fuzz seeds and the bus
// fuzzer. Found without a per-type layout: every int32 whose value is a plausible length
// (1 … the bytes after it) is a candidate length field, rewritten to the lies that make
// lcm-gen's decoder throw or allocate.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace pcvpc::test {

using Bytes = std::vector<std::uint8_t>;

/// The big-endian int32 at `at` (LCM's encoding of int32 and of every length field).
inline std::int32_t readI32(const Bytes& b, std::size_t at) {
  return static_cast<std::int32_t>((std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) |
                                   (std::uint32_t{b[at + 2]} << 8) | std::uint32_t{b[at + 3]});
}

inline void putI32(Bytes* b, std::size_t at, std::int32_t v) {
  const auto u = static_cast<std::uint32_t>(v);
  for (int i = 0; i < 4; ++i) (*b)[at + static_cast<std::size_t>(i)] = (u >> (24 - 8 * i)) & 0xff;
}

/// Offsets after the fingerprint of the int32s of `b` that could be length fields.
inline std::vector<std::size_t> lengthCandidates(const Bytes& b) {
  std::vector<std::size_t> at;
  for (std::size_t i = 8; i + 4 <= b.size(); ++i) {
    const std::int64_t v = readI32(b, i);
    if (v >= 1 && v <= static_cast<std::int64_t>(b.size() - i - 4)) at.push_back(i);
  }
  return at;
}

/// The lies told about a length field of value v: negative, zero, one too many, INT32_MAX.
inline std::vector<std::int32_t> lyingLengths(std::int32_t v) { return {-1, 0, v + 1, 0x7fffffff}; }

}  // namespace pcvpc::test
