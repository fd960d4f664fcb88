#pragma once
// Field-by-field helpers over a message's fields() list for the codec tests and the oracle tool:
// fill every field with distinct non-zero values, compare two messages, print them as JSON.
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <random>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace pcvpc::mavlink::test {

/// Sets every field from a seed: integers to small non-zero values, floats to non-integers,
/// char arrays to printable text (`text_len` characters, 0: the whole array).
class Filler {
 public:
  explicit Filler(std::uint32_t seed, int text_len = 0) : rng_(seed), text_len_(text_len) {}
  template <class T>
  void operator()(const char*, T& v) {
    v = value<T>();
  }
  template <class T, std::size_t N>
  void operator()(const char*, std::array<T, N>& a) {
    if constexpr (std::is_same_v<T, char>) {
      const std::size_t n = text_len_ > 0 ? std::min<std::size_t>(N, text_len_) : N;
      a.fill('\0');
      for (std::size_t i = 0; i < n; ++i) a[i] = static_cast<char>('a' + (rng_() % 26));
    } else {
      for (T& x : a) x = value<T>();
    }
  }
  void extensions() {}

 private:
  template <class T>
  T value() {
    if constexpr (std::is_floating_point_v<T>) {
      return static_cast<T>(std::uniform_real_distribution<double>(-1000.0, 1000.0)(rng_) + 0.25);
    } else if constexpr (std::is_same_v<T, char>) {
      return static_cast<char>('a' + (rng_() % 26));
    } else {
      // Any value of the type, never zero (a zero could end a payload and hide a layout error).
      using U = std::make_unsigned_t<T>;
      U u = 0;
      while (u == 0) u = static_cast<U>(rng_());
      if constexpr (sizeof(T) == 8)
        u = static_cast<U>((static_cast<std::uint64_t>(rng_()) << 32) | u);
      return static_cast<T>(u);
    }
  }
  std::mt19937 rng_;
  int text_len_;
};

/// Sets every extension field to zero (what an older sender, or truncation, leaves).
class ZeroExtensions {
 public:
  template <class T>
  void operator()(const char*, T& v) {
    if (ext_) v = T{};
  }
  template <class T, std::size_t N>
  void operator()(const char*, std::array<T, N>& a) {
    if (ext_) a.fill(T{});
  }
  void extensions() { ext_ = true; }

 private:
  bool ext_ = false;
};

/// Sets every field to zero.
class ZeroAll {
 public:
  template <class T>
  void operator()(const char*, T& v) {
    v = T{};
  }
  template <class T, std::size_t N>
  void operator()(const char*, std::array<T, N>& a) {
    a.fill(T{});
  }
  void extensions() {}
};

/// Every field's bytes, by name (for comparisons).
class ByteFields {
 public:
  template <class T>
  void operator()(const char* name, const T& x) {
    std::string s(sizeof(T), '\0');
    std::memcpy(&s[0], &x, sizeof(T));
    v.emplace_back(name, s);
  }
  template <class T, std::size_t N>
  void operator()(const char* name, const std::array<T, N>& x) {
    std::string s(sizeof(T) * N, '\0');
    std::memcpy(&s[0], x.data(), sizeof(T) * N);
    v.emplace_back(name, s);
  }
  void extensions() {}
  std::vector<std::pair<std::string, std::string>> v;
};

/// Compares field by field (bitwise for floats); `first_difference` names the first that differs.
template <class M>
bool sameFields(const M& a, const M& b, std::string* first_difference = nullptr) {
  ByteFields ca, cb;
  M::fields(a, ca);
  M::fields(b, cb);
  for (std::size_t i = 0; i < ca.v.size(); ++i) {
    if (ca.v[i].second != cb.v[i].second) {
      if (first_difference) *first_difference = ca.v[i].first;
      return false;
    }
  }
  return true;
}

/// The fields as one JSON object: numbers as decimal text (int64 and uint64 as strings, floats
/// with 9 significant digits, which round-trip a float exactly), char arrays as strings.
class JsonFields {
 public:
  template <class T>
  void operator()(const char* name, const T& v) {
    key(name);
    os_ << scalar(v);
  }
  template <class T, std::size_t N>
  void operator()(const char* name, const std::array<T, N>& a) {
    key(name);
    if constexpr (std::is_same_v<T, char>) {
      std::size_t n = 0;
      while (n < N && a[n] != '\0') ++n;
      os_ << '"' << std::string(a.data(), n) << '"';
    } else {
      os_ << '[';
      for (std::size_t i = 0; i < N; ++i) os_ << (i ? "," : "") << scalar(a[i]);
      os_ << ']';
    }
  }
  void extensions() {}
  std::string str() const { return "{" + os_.str() + "}"; }

 private:
  void key(const char* name) {
    if (!first_) os_ << ',';
    first_ = false;
    os_ << '"' << name << "\":";
  }
  template <class T>
  static std::string scalar(T v) {
    if constexpr (std::is_floating_point_v<T>) {
      if (std::isnan(v)) return "\"NaN\"";
      char b[40];
      std::snprintf(b, sizeof b, "%.9g", static_cast<double>(v));
      return b;
    } else if constexpr (sizeof(T) == 8) {
      return "\"" + std::to_string(v) + "\"";
    } else {
      return std::to_string(static_cast<long long>(v));
    }
  }
  std::ostringstream os_;
  bool first_ = true;
};

template <class M>
std::string toJson(const M& m) {
  JsonFields j;
  M::fields(m, j);
  return j.str();
}

}  // namespace pcvpc::mavlink::test
