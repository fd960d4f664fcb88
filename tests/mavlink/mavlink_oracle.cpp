// The codec's side of the node-mavlink check (node_mavlink_check.js), one JSON object a line:
//   mavlink_oracle describe   every known message: id, CRC_EXTRA, lengths, fields with wire offsets
//   mavlink_oracle write      frames written by the codec: per message a full one, one with a
//                             short text where it has one, one without its extensions (truncated),
//                             an all-zero one (one payload byte), and a full one with a corrupted
//                             checksum; each with its field values and its bytes in hex
//   mavlink_oracle read       hex lines on stdin, each one datagram: every frame the parser
//                             accepts, decoded, then the parser's counters for the line
#include <array>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "message_values.hpp"
#include "pcvpc/mavlink/codec.hpp"
#include "pcvpc/mavlink/parser.hpp"

namespace {

using namespace pcvpc::mavlink;
using Bytes = std::vector<std::uint8_t>;

std::string hex(const Bytes& b) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (const std::uint8_t x : b) {
    s += d[x >> 4];
    s += d[x & 15];
  }
  return s;
}

Bytes unhex(const std::string& s) {
  Bytes b;
  auto v = [](char c) { return c <= '9' ? c - '0' : (c | 0x20) - 'a' + 10; };
  for (std::size_t i = 0; i + 1 < s.size(); i += 2)
    b.push_back(static_cast<std::uint8_t>(v(s[i]) * 16 + v(s[i + 1])));
  return b;
}

void describeAll() {
  auto one = [](const MessageInfo& m) {
    std::ostringstream o;
    o << "{\"name\":\"" << m.name << "\",\"id\":" << m.id << ",\"crc_extra\":" << int{m.crc_extra}
      << ",\"base_length\":" << m.base_length << ",\"max_length\":" << m.max_length
      << ",\"fields\":[";
    for (std::size_t i = 0; i < m.fields.size(); ++i) {
      const FieldDef& f = m.fields[i];
      o << (i ? "," : "") << "{\"name\":\"" << f.name << "\",\"type\":\"" << typeName(f.type)
        << "\",\"array_length\":" << f.array_length
        << ",\"extension\":" << (f.extension ? "true" : "false") << ",\"offset\":" << f.wire_offset
        << "}";
    }
    o << "]}";
    std::cout << o.str() << "\n";
  };
  std::apply([&](auto... m) { (one(describe<decltype(m)>()), ...); }, KnownMessages{});
}

template <class M>
void writeCase(FrameWriter& w, const M& m, const char* name, bool corrupt) {
  Bytes b(kMaxFrameLength);
  b.resize(static_cast<std::size_t>(w.write(m, b.data())));
  if (corrupt) b[b.size() - 1] ^= 0x5A;  // the checksum's high byte
  std::cout << "{\"name\":\"" << M::kName << "\",\"id\":" << M::kId << ",\"case\":\"" << name
            << "\",\"expect\":\"" << (corrupt ? "rejected" : "valid") << "\",\"seq\":" << int{b[4]}
            << ",\"sysid\":" << int{b[5]} << ",\"compid\":" << int{b[6]} << ",\"len\":" << int{b[1]}
            << ",\"hex\":\"" << hex(b) << "\",\"values\":" << pcvpc::mavlink::test::toJson(m)
            << "}\n";
}

template <class M>
void writeMessage(FrameWriter& w, std::uint32_t seed) {
  M full{};
  pcvpc::mavlink::test::Filler fill(seed);
  M::fields(full, fill);
  writeCase(w, full, "full", false);
  M text{};
  pcvpc::mavlink::test::Filler short_text(seed + 1, 7);
  M::fields(text, short_text);
  writeCase(w, text, "short_text", false);
  M no_ext = full;
  pcvpc::mavlink::test::ZeroExtensions zero;
  M::fields(no_ext, zero);
  writeCase(w, no_ext, "no_extensions", false);
  M zeros{};
  pcvpc::mavlink::test::ZeroAll z;
  M::fields(zeros, z);
  writeCase(w, zeros, "zeros", false);
  writeCase(w, full, "corrupt_crc", true);
}

class Reader : public FrameParser::Sink {
 public:
  void onFrame(const Frame& f) override {
    std::string values = "null";
    std::string name = "?";
    std::apply(
        [&](auto... m) {
          ((f.header.msgid == decltype(m)::kId
                ? (values = pcvpc::mavlink::test::toJson(decodePayload<decltype(m)>(f)),
                   name = decltype(m)::kName, 0)
                : 0),
           ...);
        },
        KnownMessages{});
    std::cout << "{\"line\":" << line << ",\"name\":\"" << name << "\",\"id\":" << f.header.msgid
              << ",\"seq\":" << int{f.header.seq} << ",\"sysid\":" << int{f.header.sysid}
              << ",\"compid\":" << int{f.header.compid} << ",\"len\":" << int{f.header.len}
              << ",\"values\":" << values << "}\n";
  }
  int line = 0;
};

}  // namespace

int main(int argc, char** argv) {
  const std::string cmd = argc == 2 ? argv[1] : "";
  if (cmd == "describe") {
    describeAll();
    return 0;
  }
  if (cmd == "write") {
    FrameWriter w(1, 191);
    std::uint32_t seed = 1000;
    std::apply([&](auto... m) { (writeMessage<decltype(m)>(w, seed += 10), ...); },
               KnownMessages{});
    return 0;
  }
  if (cmd == "read") {
    Reader r;
    FrameParser p;
    std::string s;
    while (std::getline(std::cin, s)) {
      if (s.empty()) continue;
      const Bytes b = unhex(s);
      const ParserCounters before = p.counters();
      p.pushDatagram(b.data(), b.size(), r);
      const ParserCounters& c = p.counters();
      std::cout << "{\"line\":" << r.line
                << ",\"counters\":{\"frames\":" << c.frames - before.frames
                << ",\"bad_crc\":" << c.bad_crc - before.bad_crc
                << ",\"unknown_id\":" << c.unknown_id - before.unknown_id
                << ",\"length_errors\":" << c.length_errors - before.length_errors
                << ",\"garbage_bytes\":" << c.garbage_bytes - before.garbage_bytes << "}}\n";
      ++r.line;
    }
    return 0;
  }
  std::cerr << "usage: mavlink_oracle describe|write|read\n";
  return 2;
}
