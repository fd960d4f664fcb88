#include "pcvpc/evaluation/report.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace pcvpc::evaluation {

std::string num(double v, int precision) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream o;
  o << std::setprecision(precision) << v;
  return o.str();
}

std::string num(const std::optional<double>& v, int precision) {
  return v ? num(*v, precision) : "null";
}

std::optional<double> maxDefined(const std::optional<double>& a, const std::optional<double>& b) {
  if (!a) return b;
  if (!b) return a;
  return std::max(*a, *b);
}

std::optional<double> minDefined(const std::optional<double>& a, const std::optional<double>& b) {
  if (!a) return b;
  if (!b) return a;
  return std::min(*a, *b);
}

std::string jsonString(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += (c == '\n' ? ' ' : c);
  }
  return o + "\"";
}

double meanFinite(const std::vector<double>& v) {
  double s = 0;
  int n = 0;
  for (double x : v) {
    if (std::isfinite(x)) {
      s += x;
      ++n;
    }
  }
  return n ? s / n : NAN;
}

void writeMarkdownTable(std::ostream& m, const std::vector<Fields>& rows) {
  if (rows.empty()) return;
  m << "|";
  for (const auto& f : rows[0]) m << " " << f.first << " |";
  m << "\n|";
  for (std::size_t k = 0; k < rows[0].size(); ++k) m << "---|";
  m << "\n";
  for (const auto& r : rows) {
    m << "|";
    for (const auto& f : r) {
      std::string v = f.second;
      if (v.size() >= 2 && v.front() == '"') v = v.substr(1, v.size() - 2);
      if (v == "null") v = "n/a";  // undefined, as in every text the evaluation prints
      m << " " << v << " |";
    }
    m << "\n";
  }
}

}  // namespace pcvpc::evaluation
