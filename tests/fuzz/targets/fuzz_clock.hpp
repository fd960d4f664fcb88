#pragma once
#include <cstdint>

namespace pcvpc::fuzz {
/// The receiver's clock of every fuzz target [us]. The seeds' utimes (1000 … 12000 us, from
/// tests/transport/sample_messages.hpp) lie within 1 s of it, so mutants that keep their
/// timestamp reach every check after the clock's.
inline constexpr std::int64_t kReceiverUtime = 6000;
}  // namespace pcvpc::fuzz
