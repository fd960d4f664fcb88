#include "pcvpc/mavlink/message_def.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>
#include <utility>

#include "pcvpc/mavlink/crc.hpp"

namespace pcvpc::mavlink {

const char* typeName(FieldType t) {
  switch (t) {
    case FieldType::kChar:
      return "char";
    case FieldType::kUint8:
      return "uint8_t";
    case FieldType::kInt8:
      return "int8_t";
    case FieldType::kUint16:
      return "uint16_t";
    case FieldType::kInt16:
      return "int16_t";
    case FieldType::kUint32:
      return "uint32_t";
    case FieldType::kInt32:
      return "int32_t";
    case FieldType::kUint64:
      return "uint64_t";
    case FieldType::kInt64:
      return "int64_t";
    case FieldType::kFloat:
      return "float";
    case FieldType::kDouble:
      return "double";
  }
  return "?";
}

int typeSize(FieldType t) {
  switch (t) {
    case FieldType::kChar:
    case FieldType::kUint8:
    case FieldType::kInt8:
      return 1;
    case FieldType::kUint16:
    case FieldType::kInt16:
      return 2;
    case FieldType::kUint32:
    case FieldType::kInt32:
    case FieldType::kFloat:
      return 4;
    case FieldType::kUint64:
    case FieldType::kInt64:
    case FieldType::kDouble:
      return 8;
  }
  return 0;
}

MessageInfo layoutMessage(std::string name, std::uint32_t id, std::vector<FieldDef> xml_fields) {
  MessageInfo info;
  info.name = std::move(name);
  info.id = id;
  info.fields = std::move(xml_fields);
  const int n = static_cast<int>(info.fields.size());
  // Extensions come last in the XML; the base fields are the ones before the first of them.
  int base = 0;
  while (base < n && !info.fields[static_cast<std::size_t>(base)].extension) ++base;
  for (int i = base; i < n; ++i) {
    if (!info.fields[static_cast<std::size_t>(i)].extension) {
      throw std::invalid_argument(info.name + ": a base field after <extensions/>");
    }
  }
  info.wire_order.resize(static_cast<std::size_t>(n));
  std::iota(info.wire_order.begin(), info.wire_order.end(), 0);
  // Base fields by element size, largest first; equal sizes keep their XML order (stable).
  std::stable_sort(info.wire_order.begin(), info.wire_order.begin() + base, [&](int a, int b) {
    return typeSize(info.fields[static_cast<std::size_t>(a)].type) >
           typeSize(info.fields[static_cast<std::size_t>(b)].type);
  });
  int offset = 0;
  for (int k = 0; k < n; ++k) {
    FieldDef& f =
        info.fields[static_cast<std::size_t>(info.wire_order[static_cast<std::size_t>(k)])];
    f.wire_offset = offset;
    offset += f.size();
    if (k + 1 == base) info.base_length = offset;
  }
  if (base == 0) info.base_length = 0;
  info.max_length = offset;
  if (info.max_length > 255) throw std::invalid_argument(info.name + ": payload above 255 bytes");
  info.crc_extra = computeCrcExtra(info);
  return info;
}

std::uint8_t computeCrcExtra(const MessageInfo& info) {
  std::uint16_t crc = crcAccumulate(info.name + " ");
  for (const int i : info.wire_order) {
    const FieldDef& f = info.fields[static_cast<std::size_t>(i)];
    if (f.extension) break;  // extensions are last in wire order and never hashed
    crc = crcAccumulate(std::string(typeName(f.type)) + " ", crc);
    crc = crcAccumulate(f.name + " ", crc);
    if (f.array_length > 0) crc = crcAccumulate(static_cast<std::uint8_t>(f.array_length), crc);
  }
  return static_cast<std::uint8_t>((crc & 0xFF) ^ (crc >> 8));
}

}  // namespace pcvpc::mavlink
