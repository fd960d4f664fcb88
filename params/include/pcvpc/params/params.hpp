#pragma once
/// @file
/// Validated YAML parameter loading shared by every component.
///
/// Each component has one params struct with in-class defaults and a `load(ParamReader&)` that
/// reads every field with its allowed range:
///
///     struct MotorParams {
///       double tau_up_s = 0.0125;  ///< motor time constant, spin-up [s]
///       void load(params::ParamReader& r) { r.read("tau_up_s", tau_up_s, 1e-4, 1.0); }
///     };
///
/// Unknown keys, wrong types, out-of-range or non-finite values throw `ConfigError`, whose message
/// is one line naming the file, the dotted key and the allowed range. Binaries catch it with
/// `runOrExit2()` and exit with code 2. A missing key keeps the in-class default.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace YAML {
class Node;
}

namespace pcvpc::params {

/// A configuration error; `what()` is one line: "<file>: key '<a.b>': <problem>".
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Reads one YAML mapping, tracking which keys were consumed so that `finish()` can reject the
/// rest.
class ParamReader {
 public:
  /// Parses `path`; throws ConfigError naming the file when it cannot be read or parsed.
  static ParamReader fromFile(const std::string& path);
  /// Parses YAML text; `source_name` stands in for the file name in messages.
  static ParamReader fromString(const std::string& yaml, const std::string& source_name);
  /// A reader with no keys: every field keeps its default.
  static ParamReader empty(const std::string& source_name = "<defaults>");

  ParamReader(ParamReader&&) noexcept;
  ParamReader& operator=(ParamReader&&) noexcept;
  ~ParamReader();

  bool has(const std::string& key) const;

  /// Scalars. Ranges are inclusive; non-finite values are always rejected.
  void read(const std::string& key, double& value, double min, double max);
  void read(const std::string& key, int& value, int min, int max);
  void read(const std::string& key, std::int64_t& value, std::int64_t min, std::int64_t max);
  void read(const std::string& key, bool& value);
  /// String; when `allowed` is non-empty the value must be one of them.
  void read(const std::string& key, std::string& value,
            const std::vector<std::string>& allowed = {});
  /// Fixed-size vectors given as YAML sequences; every element within [min, max].
  void read(const std::string& key, Eigen::Vector2d& value, double min, double max);
  void read(const std::string& key, Eigen::Vector3d& value, double min, double max);
  void read(const std::string& key, Eigen::Vector4d& value, double min, double max);
  /// Variable-length numeric list, with element range and length range.
  void read(const std::string& key, std::vector<double>& value, double min, double max,
            std::size_t min_len = 0, std::size_t max_len = 1u << 20);
  /// Variable-length integer list, with element range and length range.
  void read(const std::string& key, std::vector<int>& value, int min, int max,
            std::size_t min_len = 0, std::size_t max_len = 1u << 20);
  /// Quaternion given as [w, x, y, z]; must have norm within 1e-3 of one, is normalised.
  void readQuaternion(const std::string& key, Eigen::Quaterniond& value);
  /// Angle given in degrees under `key` (which should end in `_deg`), stored in radians.
  void readDegrees(const std::string& key, double& value_rad, double min_deg, double max_deg);

  /// Nested mapping. Calls `fn(child)` when the key exists (then finishes the child).
  void section(const std::string& key, const std::function<void(ParamReader&)>& fn);
  /// Sequence of mappings; calls `fn(index, child)` for each element.
  void sequence(const std::string& key, const std::function<void(std::size_t, ParamReader&)>& fn);

  /// Throws ConfigError for a problem with `key` (cross-field checks in a params struct).
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const;

  /// Rejects any key of this mapping that no read/section consumed.
  void finish();

  const std::string& sourceName() const { return source_; }

 private:
  ParamReader(std::unique_ptr<YAML::Node> node, std::string source, std::string prefix);
  std::string qualified(const std::string& key) const;
  YAML::Node child(const std::string& key);  // marks consumed
  // The sequence under `key` (undefined when absent) after checking its shape and length;
  // `elements` describes them for the message ("numbers in [0, 1]").
  YAML::Node list(const std::string& key, const std::string& elements, std::size_t min_len,
                  std::size_t max_len);
  // `n` as an integer in [min, max]; fails naming `key`.
  std::int64_t integer(const YAML::Node& n, const std::string& key, std::int64_t min,
                       std::int64_t max) const;

  std::unique_ptr<YAML::Node> node_;  // a mapping or null (empty)
  std::string source_;
  std::string prefix_;  // dotted path of this mapping, "" at the top
  std::set<std::string> consumed_;
};

/// Loads `params` from `path` (or keeps defaults when `path` is empty): calls params.load(reader)
/// and then reader.finish().
template <class Params>
Params loadParams(const std::string& path) {
  Params p;
  ParamReader r = path.empty() ? ParamReader::empty() : ParamReader::fromFile(path);
  p.load(r);
  r.finish();
  return p;
}

/// Loads params from a YAML string (tests).
template <class Params>
Params loadParamsFromString(const std::string& yaml, const std::string& name = "<string>") {
  Params p;
  ParamReader r = ParamReader::fromString(yaml, name);
  p.load(r);
  r.finish();
  return p;
}

/// Runs `body`; a ConfigError prints "config error: <what>" to stderr and returns 2.
/// Other exceptions print and return 1. Used by every binary's main().
int runOrExit2(const std::function<int()>& body);

}  // namespace pcvpc::params
