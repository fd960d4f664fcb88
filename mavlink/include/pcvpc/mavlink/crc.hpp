#pragma once
/// @file
/// CRC-16/MCRF4XX, MAVLink's checksum ("X.25" in its generator): polynomial 0x1021 reflected,
/// initial value 0xFFFF, no final XOR. A frame's checksum covers every byte after the start byte
/// up to the end of the payload, then the message's CRC_EXTRA byte.

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace pcvpc::mavlink {

inline constexpr std::uint16_t kCrcInit = 0xFFFF;

/// One byte into the running checksum `crc`.
constexpr std::uint16_t crcAccumulate(std::uint8_t byte, std::uint16_t crc) {
  std::uint8_t tmp = static_cast<std::uint8_t>(byte ^ static_cast<std::uint8_t>(crc & 0xFF));
  tmp = static_cast<std::uint8_t>(tmp ^ static_cast<std::uint8_t>(tmp << 4));
  return static_cast<std::uint16_t>((crc >> 8) ^ (std::uint16_t{tmp} << 8) ^
                                    (std::uint16_t{tmp} << 3) ^ (std::uint16_t{tmp} >> 4));
}

/// `n` bytes at `data` into `crc`.
constexpr std::uint16_t crcAccumulate(const std::uint8_t* data, std::size_t n,
                                      std::uint16_t crc = kCrcInit) {
  for (std::size_t i = 0; i < n; ++i) crc = crcAccumulate(data[i], crc);
  return crc;
}

/// The characters of `s` into `crc` (CRC_EXTRA is a checksum over names and types).
constexpr std::uint16_t crcAccumulate(std::string_view s, std::uint16_t crc = kCrcInit) {
  for (const char c : s) crc = crcAccumulate(static_cast<std::uint8_t>(c), crc);
  return crc;
}

}  // namespace pcvpc::mavlink
