#pragma once
/// @file
/// A MAVLink message described once, as its XML definition gives it, and what follows from that
/// description: the wire layout and CRC_EXTRA.
///
/// Each message struct (messages.hpp) lists its fields in XML order in one static template
///
///     template <class M, class V>
///     static void fields(M& m, V& v) {
///       v("time_boot_ms", m.time_boot_ms);   // uint32_t
///       v("q", m.q);                         // float[4]: std::array<float, 4>
///       v.extensions();                      // <extensions/>: the fields after it are extensions
///       v("thrust_body", m.thrust_body);
///     }
///
/// with the XML's names and C types (`char[N]` is `std::array<char, N>`; HEARTBEAT's
/// `uint8_t_mavlink_version` is a `uint8_t`, which is what CRC_EXTRA uses for it). From that one
/// list come the description (describe<M>()), encoding and decoding (codec.hpp).
///
/// Wire order (MAVLink serialisation): the non-extension fields sorted by the size of their
/// element type, largest first, stable (fields of one size keep their XML order; an array sorts by
/// its element); then the extension fields in XML order. CRC_EXTRA: the checksum of "NAME ", then
/// for every non-extension field in wire order "type " and "name " and, for an array, its length
/// as one byte; the two bytes of that checksum XORed into one.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

namespace pcvpc::mavlink {

/// MAVLink's field types (the C names of the XML).
enum class FieldType : std::uint8_t {
  kChar,
  kUint8,
  kInt8,
  kUint16,
  kInt16,
  kUint32,
  kInt32,
  kUint64,
  kInt64,
  kFloat,
  kDouble,
};

/// "uint8_t", "float", "char", … as the XML writes them (and CRC_EXTRA hashes them).
const char* typeName(FieldType t);
/// Bytes of one element on the wire.
int typeSize(FieldType t);

/// One field as the XML declares it, and its place on the wire.
struct FieldDef {
  std::string name;
  FieldType type = FieldType::kUint8;
  int array_length = 0;    ///< 0: a scalar; N: type[N]
  bool extension = false;  ///< after <extensions/>
  int wire_offset = 0;     ///< byte offset in the payload (from the wire order) [bytes]
  int size() const { return typeSize(type) * (array_length == 0 ? 1 : array_length); }
};

/// A message's description and its derived layout.
struct MessageInfo {
  std::string name;
  std::uint32_t id = 0;
  std::vector<FieldDef> fields;  ///< XML order, wire_offset set
  std::vector<int> wire_order;   ///< indices into fields, in wire order
  int base_length = 0;           ///< bytes of the non-extension fields [bytes]
  int max_length = 0;            ///< bytes of every field: the untruncated payload [bytes]
  std::uint8_t crc_extra = 0;
};

/// The layout and CRC_EXTRA of a message given its fields in XML order (the MAVLink rules above).
MessageInfo layoutMessage(std::string name, std::uint32_t id, std::vector<FieldDef> xml_fields);

/// CRC_EXTRA of a described message (wire order and the non-extension fields).
std::uint8_t computeCrcExtra(const MessageInfo& info);

namespace detail {

template <class T>
struct FieldTypeOf;
template <>
struct FieldTypeOf<char> : std::integral_constant<FieldType, FieldType::kChar> {};
template <>
struct FieldTypeOf<std::uint8_t> : std::integral_constant<FieldType, FieldType::kUint8> {};
template <>
struct FieldTypeOf<std::int8_t> : std::integral_constant<FieldType, FieldType::kInt8> {};
template <>
struct FieldTypeOf<std::uint16_t> : std::integral_constant<FieldType, FieldType::kUint16> {};
template <>
struct FieldTypeOf<std::int16_t> : std::integral_constant<FieldType, FieldType::kInt16> {};
template <>
struct FieldTypeOf<std::uint32_t> : std::integral_constant<FieldType, FieldType::kUint32> {};
template <>
struct FieldTypeOf<std::int32_t> : std::integral_constant<FieldType, FieldType::kInt32> {};
template <>
struct FieldTypeOf<std::uint64_t> : std::integral_constant<FieldType, FieldType::kUint64> {};
template <>
struct FieldTypeOf<std::int64_t> : std::integral_constant<FieldType, FieldType::kInt64> {};
template <>
struct FieldTypeOf<float> : std::integral_constant<FieldType, FieldType::kFloat> {};
template <>
struct FieldTypeOf<double> : std::integral_constant<FieldType, FieldType::kDouble> {};

/// Collects the fields of a message's fields() list.
class Describer {
 public:
  template <class T>
  void operator()(const char* name, const T&) {
    add(name, FieldTypeOf<T>::value, 0);
  }
  template <class T, std::size_t N>
  void operator()(const char* name, const std::array<T, N>&) {
    static_assert(N >= 1 && N <= 255, "a MAVLink array has 1..255 elements");
    add(name, FieldTypeOf<T>::value, static_cast<int>(N));
  }
  void extensions() { extension_ = true; }
  std::vector<FieldDef> fields;

 private:
  void add(const char* name, FieldType t, int n) {
    FieldDef f;
    f.name = name;
    f.type = t;
    f.array_length = n;
    f.extension = extension_;
    fields.push_back(f);
  }
  bool extension_ = false;
};

}  // namespace detail

/// The description of message struct M (built once).
template <class M>
const MessageInfo& describe() {
  static const MessageInfo info = [] {
    M m{};
    detail::Describer d;
    M::fields(m, d);
    return layoutMessage(M::kName, M::kId, std::move(d.fields));
  }();
  return info;
}

}  // namespace pcvpc::mavlink
