#pragma once
/// @file
/// Small text helpers shared by the flight summary and the experiments' reports (summary.json rows,
/// summary.md tables).

#include <limits>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace pcvpc::evaluation {

/// A number as JSON text ("null" when not finite), `precision` significant digits.
std::string num(double v, int precision = 4);
/// A value the flight may not define as JSON text: num(*v), or "null" when it is undefined.
std::string num(const std::optional<double>& v, int precision = 4);
/// The value, or NaN when it is undefined (for meanFinite and plot columns, which skip NaN).
inline double orNan(const std::optional<double>& v) {
  return v.value_or(std::numeric_limits<double>::quiet_NaN());
}
/// The larger (smaller) of two values either of which the flight may not define: undefined only
/// when both are.
std::optional<double> maxDefined(const std::optional<double>& a, const std::optional<double>& b);
std::optional<double> minDefined(const std::optional<double>& a, const std::optional<double>& b);
/// A JSON string literal (quotes and backslashes escaped, newlines as spaces).
std::string jsonString(const std::string& s);
/// Mean of the finite values (NaN when there are none).
double meanFinite(const std::vector<double>& v);

/// An ordered list of (key, JSON value text): one row of a table.
using Fields = std::vector<std::pair<std::string, std::string>>;

/// Builder of a row: set(key, value) appends a JSON-formatted field.
struct Row {
  Fields fields;
  Row& set(const std::string& k, double v) { return raw(k, num(v)); }
  Row& set(const std::string& k, const std::optional<double>& v) { return raw(k, num(v)); }
  Row& set(const std::string& k, int v) { return raw(k, std::to_string(v)); }
  Row& set(const std::string& k, bool v) { return raw(k, v ? "true" : "false"); }
  Row& set(const std::string& k, const std::string& v) { return raw(k, jsonString(v)); }
  Row& raw(const std::string& k, const std::string& v) {
    fields.emplace_back(k, v);
    return *this;
  }
};

/// A Markdown table with the keys of the first row as the header (string quotes stripped, null as
/// n/a).
void writeMarkdownTable(std::ostream& out, const std::vector<Fields>& rows);

}  // namespace pcvpc::evaluation
