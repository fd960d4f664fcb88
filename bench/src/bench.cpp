#include "pcvpc/bench/bench.hpp"

#include <sched.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <numeric>
#include <sstream>

namespace pcvpc::bench {

std::map<std::string, BenchEntry>& benchRegistry() {
  static std::map<std::string, BenchEntry> registry;
  return registry;
}

double Samples::percentile(double p) const {
  if (v_.empty()) return std::nan("");
  std::vector<double> s = v_;
  std::sort(s.begin(), s.end());
  const double rank = std::ceil(p / 100.0 * static_cast<double>(s.size()));
  const std::size_t idx =
      static_cast<std::size_t>(std::clamp(rank, 1.0, static_cast<double>(s.size()))) - 1;
  return s[idx];
}

double Samples::max() const {
  return v_.empty() ? std::nan("") : *std::max_element(v_.begin(), v_.end());
}

double Samples::mean() const {
  return v_.empty() ? std::nan("")
                    : std::accumulate(v_.begin(), v_.end(), 0.0) / static_cast<double>(v_.size());
}

namespace {
std::string quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}
}  // namespace

JsonLine& JsonLine::addRaw(const std::string& key, const std::string& json) {
  if (!body_.empty()) body_ += ", ";
  body_ += quote(key) + ": " + json;
  return *this;
}
JsonLine& JsonLine::add(const std::string& key, double v) {
  if (!std::isfinite(v)) return addRaw(key, "null");
  std::ostringstream os;
  os << std::setprecision(6) << v;
  return addRaw(key, os.str());
}
JsonLine& JsonLine::add(const std::string& key, std::int64_t v) {
  return addRaw(key, std::to_string(v));
}
JsonLine& JsonLine::add(const std::string& key, const std::string& v) {
  return addRaw(key, quote(v));
}
JsonLine& JsonLine::add(const std::string& key, bool v) {
  return addRaw(key, v ? "true" : "false");
}
void JsonLine::print() const { std::cout << str() << std::endl; }

double peakRssMb() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("VmHWM:", 0) == 0) {
      std::istringstream is(line.substr(6));
      double kb = 0;
      is >> kb;
      return kb / 1024.0;
    }
  }
  return std::nan("");
}

bool pinToOneCore(int core) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(core, &set);
  return sched_setaffinity(0, sizeof(set), &set) == 0;
}

}  // namespace pcvpc::bench
