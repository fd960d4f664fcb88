#include "pcvpc/params/params.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <iostream>
#include <sstream>

namespace pcvpc::params {
namespace {

std::string fmt(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

std::string rangeText(double min, double max) { return "[" + fmt(min) + ", " + fmt(max) + "]"; }

}  // namespace

ParamReader::ParamReader(std::unique_ptr<YAML::Node> node, std::string source, std::string prefix)
    : node_(std::move(node)), source_(std::move(source)), prefix_(std::move(prefix)) {}
ParamReader::ParamReader(ParamReader&&) noexcept = default;
ParamReader& ParamReader::operator=(ParamReader&&) noexcept = default;
ParamReader::~ParamReader() = default;

ParamReader ParamReader::fromString(const std::string& yaml, const std::string& source_name) {
  YAML::Node n;
  try {
    n = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source_name + ": YAML parse error at line " +
                      std::to_string(e.mark.line + 1) + ", column " +
                      std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  if (!n.IsNull() && !n.IsMap()) {
    throw ConfigError(source_name + ": top level must be a mapping of key: value");
  }
  return ParamReader(std::make_unique<YAML::Node>(n), source_name, "");
}

ParamReader ParamReader::fromFile(const std::string& path) {
  YAML::Node n;
  try {
    n = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ConfigError(path + ": cannot open file");
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": YAML parse error at line " + std::to_string(e.mark.line + 1) +
                      ", column " + std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  if (!n.IsNull() && !n.IsMap())
    throw ConfigError(path + ": top level must be a mapping of key: value");
  return ParamReader(std::make_unique<YAML::Node>(n), path, "");
}

ParamReader ParamReader::empty(const std::string& source_name) {
  return ParamReader(std::make_unique<YAML::Node>(), source_name, "");
}

std::string ParamReader::qualified(const std::string& key) const {
  return prefix_.empty() ? key : prefix_ + "." + key;
}

void ParamReader::fail(const std::string& key, const std::string& problem) const {
  throw ConfigError(source_ + ": key '" + qualified(key) + "': " + problem);
}

bool ParamReader::has(const std::string& key) const {
  return node_->IsMap() && (*node_)[key].IsDefined();
}

YAML::Node ParamReader::child(const std::string& key) {
  consumed_.insert(key);
  if (!node_->IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  const YAML::Node& self = *node_;
  return self[key];
}

namespace {
// Parses a scalar as double; throws a plain string on failure.
bool parseDouble(const YAML::Node& n, double* out) {
  if (!n.IsScalar()) return false;
  const std::string& s = n.Scalar();
  // YAML spellings of non-finite values are parsed so they can be rejected with a clear message.
  if (s == ".nan" || s == ".NaN" || s == ".NAN" || s == "nan" || s == "NaN") {
    *out = std::nan("");
    return true;
  }
  if (s == ".inf" || s == ".Inf" || s == "inf" || s == "+.inf" || s == "+inf") {
    *out = HUGE_VAL;
    return true;
  }
  if (s == "-.inf" || s == "-.Inf" || s == "-inf") {
    *out = -HUGE_VAL;
    return true;
  }
  try {
    std::size_t pos = 0;
    double v = std::stod(s, &pos);
    if (pos != s.size()) return false;
    *out = v;
    return true;
  } catch (...) {
    return false;
  }
}
}  // namespace

void ParamReader::read(const std::string& key, double& value, double min, double max) {
  YAML::Node n = child(key);
  if (!n.IsDefined()) return;
  double v = 0;
  if (!parseDouble(n, &v)) fail(key, "expected a number in " + rangeText(min, max));
  if (!std::isfinite(v))
    fail(key, "value " + fmt(v) + " is not finite; allowed " + rangeText(min, max));
  if (v < min || v > max) fail(key, "value " + fmt(v) + " out of range " + rangeText(min, max));
  value = v;
}

std::int64_t ParamReader::integer(const YAML::Node& n, const std::string& key, std::int64_t min,
                                  std::int64_t max) const {
  const std::string range = "[" + std::to_string(min) + ", " + std::to_string(max) + "]";
  if (!n.IsScalar()) fail(key, "expected an integer in " + range);
  std::int64_t v = 0;
  try {
    std::size_t pos = 0;
    v = std::stoll(n.Scalar(), &pos);
    if (pos != n.Scalar().size())
      fail(key, "expected an integer in " + range + ", got '" + n.Scalar() + "'");
  } catch (const ConfigError&) {
    throw;
  } catch (...) {
    fail(key, "expected an integer in " + range + ", got '" + n.Scalar() + "'");
  }
  if (v < min || v > max) fail(key, "value " + std::to_string(v) + " out of range " + range);
  return v;
}

void ParamReader::read(const std::string& key, std::int64_t& value, std::int64_t min,
                       std::int64_t max) {
  YAML::Node n = child(key);
  if (!n.IsDefined()) return;
  value = integer(n, key, min, max);
}

YAML::Node ParamReader::list(const std::string& key, const std::string& elements,
                             std::size_t min_len, std::size_t max_len) {
  YAML::Node n = child(key);
  if (!n.IsDefined()) return n;
  const std::string what = "expected a list of " + std::to_string(min_len) +
                           (max_len == min_len ? "" : ".." + std::to_string(max_len)) + " " +
                           elements;
  if (!n.IsSequence()) fail(key, what);
  if (n.size() < min_len || n.size() > max_len) {
    fail(key, what + ", got " + std::to_string(n.size()) + " elements");
  }
  return n;
}

void ParamReader::read(const std::string& key, std::vector<int>& value, int min, int max,
                       std::size_t min_len, std::size_t max_len) {
  const YAML::Node n =
      list(key, "integers in [" + std::to_string(min) + ", " + std::to_string(max) + "]", min_len,
           max_len);
  if (!n.IsDefined()) return;
  std::vector<int> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    out.push_back(static_cast<int>(integer(n[i], key + "[" + std::to_string(i) + "]", min, max)));
  }
  value = out;
}

void ParamReader::read(const std::string& key, int& value, int min, int max) {
  std::int64_t v = value;
  read(key, v, min, max);
  value = static_cast<int>(v);
}

void ParamReader::read(const std::string& key, bool& value) {
  YAML::Node n = child(key);
  if (!n.IsDefined()) return;
  if (!n.IsScalar()) fail(key, "expected true or false");
  const std::string& s = n.Scalar();
  if (s == "true" || s == "True" || s == "TRUE") {
    value = true;
  } else if (s == "false" || s == "False" || s == "FALSE") {
    value = false;
  } else {
    fail(key, "expected true or false, got '" + s + "'");
  }
}

void ParamReader::read(const std::string& key, std::string& value,
                       const std::vector<std::string>& allowed) {
  YAML::Node n = child(key);
  if (!n.IsDefined()) return;
  std::string options;
  for (const auto& a : allowed) options += (options.empty() ? "" : ", ") + a;
  if (!n.IsScalar())
    fail(key, allowed.empty() ? "expected a string" : "expected one of {" + options + "}");
  const std::string& s = n.Scalar();
  if (!allowed.empty()) {
    bool ok = false;
    for (const auto& a : allowed) ok = ok || a == s;
    if (!ok) fail(key, "value '" + s + "' not one of {" + options + "}");
  }
  value = s;
}

void ParamReader::read(const std::string& key, std::vector<double>& value, double min, double max,
                       std::size_t min_len, std::size_t max_len) {
  const YAML::Node n = list(key, "numbers in " + rangeText(min, max), min_len, max_len);
  if (!n.IsDefined()) return;
  std::vector<double> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    double v = 0;
    const std::string elem = key + "[" + std::to_string(i) + "]";
    if (!parseDouble(n[i], &v)) fail(elem, "expected a number in " + rangeText(min, max));
    if (!std::isfinite(v))
      fail(elem, "value " + fmt(v) + " is not finite; allowed " + rangeText(min, max));
    if (v < min || v > max) fail(elem, "value " + fmt(v) + " out of range " + rangeText(min, max));
    out.push_back(v);
  }
  value = out;
}

namespace {
template <int N>
void readFixed(ParamReader& r, const std::string& key, Eigen::Matrix<double, N, 1>& value,
               double min, double max) {
  std::vector<double> v;
  r.read(key, v, min, max, N, N);
  if (v.empty()) return;
  for (int i = 0; i < N; ++i) value[i] = v[static_cast<std::size_t>(i)];
}
}  // namespace

void ParamReader::read(const std::string& key, Eigen::Vector2d& value, double min, double max) {
  readFixed<2>(*this, key, value, min, max);
}
void ParamReader::read(const std::string& key, Eigen::Vector3d& value, double min, double max) {
  readFixed<3>(*this, key, value, min, max);
}
void ParamReader::read(const std::string& key, Eigen::Vector4d& value, double min, double max) {
  readFixed<4>(*this, key, value, min, max);
}

void ParamReader::readQuaternion(const std::string& key, Eigen::Quaterniond& value) {
  if (!has(key)) {
    consumed_.insert(key);
    return;
  }
  Eigen::Vector4d wxyz = Eigen::Vector4d::Zero();
  read(key, wxyz, -1.0 - 1e-3, 1.0 + 1e-3);
  if (std::abs(wxyz.norm() - 1.0) > 1e-3) {
    fail(key,
         "quaternion [w, x, y, z] must have unit norm (within 1e-3), norm is " + fmt(wxyz.norm()));
  }
  wxyz.normalize();
  value = Eigen::Quaterniond(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
}

void ParamReader::readDegrees(const std::string& key, double& value_rad, double min_deg,
                              double max_deg) {
  double deg = value_rad * 180.0 / M_PI;
  read(key, deg, min_deg, max_deg);
  value_rad = deg * M_PI / 180.0;
}

void ParamReader::section(const std::string& key, const std::function<void(ParamReader&)>& fn) {
  YAML::Node n = child(key);
  if (!n.IsDefined() || n.IsNull()) return;
  if (!n.IsMap()) fail(key, "expected a mapping of key: value");
  ParamReader sub(std::make_unique<YAML::Node>(n), source_, qualified(key));
  fn(sub);
  sub.finish();
}

void ParamReader::sequence(const std::string& key,
                           const std::function<void(std::size_t, ParamReader&)>& fn) {
  YAML::Node n = child(key);
  if (!n.IsDefined() || n.IsNull()) return;
  if (!n.IsSequence()) fail(key, "expected a list");
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string elem = qualified(key) + "[" + std::to_string(i) + "]";
    if (!n[i].IsMap()) throw ConfigError(source_ + ": key '" + elem + "': expected a mapping");
    ParamReader sub(std::make_unique<YAML::Node>(n[i]), source_, elem);
    fn(i, sub);
    sub.finish();
  }
}

void ParamReader::finish() {
  if (!node_->IsMap()) return;
  for (const auto& kv : *node_) {
    const std::string k = kv.first.as<std::string>();
    if (consumed_.count(k) == 0) {
      std::string known;
      for (const auto& c : consumed_) known += (known.empty() ? "" : ", ") + c;
      fail(k, "unknown key (known keys: " + known + ")");
    }
  }
}

int runOrExit2(const std::function<int()>& body) {
  try {
    return body();
  } catch (const ConfigError& e) {
    std::cerr << "config error: " << e.what() << std::endl;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << std::endl;
    return 1;
  }
}

}  // namespace pcvpc::params
