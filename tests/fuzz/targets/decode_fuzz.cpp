// libFuzzer target: one LCM message type through decodeChecked(), the receive path every node,
// runner and log tool uses (checkWire, decode, finiteness, the receiver's clock). Built once per
// type with -DPCVPC_FUZZ_MSG=<type>. Besides the sanitizers' own checks it aborts when
//  - lcm-gen's decoder threw on a payload checkWire() passed (a gap in checkWire, which
//    decodeChecked's catch would otherwise hide),
//  - a payload is neither accepted nor dropped exactly once (a reason was lost or double-counted),
//  - an accepted payload does not re-encode to its own bytes (a partial or reinterpreted decode),
//  - an accepted payload carries a non-finite number or a utime more than 1 s from the clock.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

#include "fuzz_clock.hpp"
#include "pcvpc/transport/hygiene.hpp"

using Msg = pcvpc::PCVPC_FUZZ_MSG;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > static_cast<std::size_t>(std::numeric_limits<int>::max())) return 0;
  pcvpc::transport::InputCounters c;
  const auto m = pcvpc::transport::decodeChecked<Msg>(data, static_cast<int>(size),
                                                      pcvpc::fuzz::kReceiverUtime, &c);
  if (c.decoder_threw != 0 || c.received + c.dropped() != 1) std::abort();
  if (!m) return 0;
  if (c.received != 1 || !pcvpc::transport::allFinite(*m)) std::abort();
  if (m->utime > pcvpc::fuzz::kReceiverUtime + pcvpc::transport::kMaxClockSkewUs ||
      m->utime < pcvpc::fuzz::kReceiverUtime - pcvpc::transport::kMaxClockSkewUs)
    std::abort();
  std::vector<std::uint8_t> again(static_cast<std::size_t>(m->getEncodedSize()));
  if (m->encode(again.data(), 0, static_cast<int>(again.size())) != static_cast<int>(size) ||
      std::memcmp(again.data(), data, size) != 0)
    std::abort();
  return 0;
}
