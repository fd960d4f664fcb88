#pragma once
/// @file
/// Small text helpers shared by the experiments' reports (summary.json rows, summary.md tables).

#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace pcvpc::experiments {

/// A number as JSON text ("null" when not finite), `precision` significant digits.
std::string num(double v, int precision = 4);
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
  Row& set(const std::string& k, int v) { return raw(k, std::to_string(v)); }
  Row& set(const std::string& k, bool v) { return raw(k, v ? "true" : "false"); }
  Row& set(const std::string& k, const std::string& v) { return raw(k, jsonString(v)); }
  Row& raw(const std::string& k, const std::string& v) {
    fields.emplace_back(k, v);
    return *this;
  }
};

/// A Markdown table with the keys of the first row as the header (string quotes stripped).
void writeMarkdownTable(std::ostream& out, const std::vector<Fields>& rows);

}  // namespace pcvpc::experiments
