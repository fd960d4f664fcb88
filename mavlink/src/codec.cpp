#include "pcvpc/mavlink/codec.hpp"

#include <tuple>
#include <unordered_map>

#include "pcvpc/mavlink/crc.hpp"

namespace pcvpc::mavlink {
namespace {

template <class... M>
std::unordered_map<std::uint32_t, const MessageInfo*> registryOf(std::tuple<M...>*) {
  return {{M::kId, &describe<M>()}...};
}

}  // namespace

const MessageInfo* findMessage(std::uint32_t msgid) {
  static const auto registry = registryOf(static_cast<KnownMessages*>(nullptr));
  const auto it = registry.find(msgid);
  return it == registry.end() ? nullptr : it->second;
}

int truncatedLength(const std::uint8_t* payload, int max_length) {
  int len = max_length;
  while (len > 1 && payload[len - 1] == 0) --len;
  return len;
}

int FrameWriter::writePayload(std::uint32_t msgid, std::uint8_t crc_extra,
                              const std::uint8_t* payload, int len, std::uint8_t* out) {
  if (len < 0) len = 0;
  if (len > kMaxPayloadLength) len = kMaxPayloadLength;
  out[0] = kStx;
  out[1] = static_cast<std::uint8_t>(len);
  out[2] = 0;  // incompat_flags: never signed
  out[3] = 0;  // compat_flags
  out[4] = seq_++;
  out[5] = sysid_;
  out[6] = compid_;
  out[7] = static_cast<std::uint8_t>(msgid & 0xFF);
  out[8] = static_cast<std::uint8_t>((msgid >> 8) & 0xFF);
  out[9] = static_cast<std::uint8_t>((msgid >> 16) & 0xFF);
  for (int i = 0; i < len; ++i) out[kHeaderLength + i] = payload[i];
  std::uint16_t crc = crcAccumulate(out + 1, static_cast<std::size_t>(kHeaderLength - 1 + len));
  crc = crcAccumulate(crc_extra, crc);
  out[kHeaderLength + len] = static_cast<std::uint8_t>(crc & 0xFF);
  out[kHeaderLength + len + 1] = static_cast<std::uint8_t>(crc >> 8);
  return kHeaderLength + len + kChecksumLength;
}

}  // namespace pcvpc::mavlink
