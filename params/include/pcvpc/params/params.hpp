#pragma once
/// @file
/// Validated YAML parameter loading shared by every component.
///
/// Each component has one params struct with in-class defaults and a member template `visit`
/// that declares every field once: its YAML key (equal to the field name), its allowed range and
/// its description with the unit:
///
///     struct MotorParams {
///       double tau_up_s = 0.0125;
///       double tau_down_s = 0.025;
///       template <class V>
///       void visit(V& v) {
///         v.field("tau_up_s", tau_up_s, 1e-4, 1.0, "time constant, spin-up [s]");
///         v.field("tau_down_s", tau_down_s, 1e-4, 1.0, "time constant, spin-down [s]");
///         v.check("tau_down_s", tau_down_s >= tau_up_s, "must be at least tau_up_s");
///       }
///     };
///
/// From that one list come loading (`loadParams`, through FieldReader and ParamReader),
/// `validate()` of a struct built in code (FieldValidator) and the documented default YAML of
/// config/ (`defaultYaml`, through YamlWriter). A visitor offers `field` (numbers, fixed vectors,
/// numeric lists), `flag` (a bool, or a DerivedFlag), `choice`, `quaternion`, `degrees`, `section`
/// (a nested params struct), `check` (a cross-field condition, evaluated where it stands in the
/// list), `normalise` (stores a loaded direction as a unit vector) and `derive` (a DerivedFlag the
/// file left unset takes its rule's value once loaded). A `std::optional` member given to `field`,
/// `choice`, `quaternion` or `degrees` is a key that may be absent: loading sets it only where the file holds
/// the key, validation checks it only when set, and writing leaves it out while unset (a section of
/// a scenario that sets only the keys it names, sim::VehicleSpec).
///
/// Layers: `overlayParams` loads a file over a struct that already holds values (another file's,
/// or code's): only the keys the file holds change, so files stack in order of precedence
/// (runner::stackFor: built-in defaults < scenario < --config < command line).
///
/// Unknown keys, wrong types, out-of-range or non-finite values throw `ConfigError`, whose message
/// is one line naming the file, the dotted key and the allowed range. Binaries catch it with
/// `runOrExit2()` and exit with code 2. A missing key keeps the in-class default.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace YAML {
class Node;
}

namespace pcvpc::params {

/// A configuration error; `what()` is one line: "<file>: key '<a.b>': <problem>".
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  /// "<source>: key '<key>': <problem>", its parts kept: a caller that loaded a key on behalf of
  /// another (a scenario's vehicle key set on a node's key) names the key the user wrote.
  ConfigError(const std::string& source, const std::string& key, const std::string& problem)
      : std::runtime_error(source + ": key '" + key + "': " + problem),
        key_(key),
        problem_(problem) {}
  /// The dotted key and the problem when the error names one key; empty otherwise.
  const std::string& key() const { return key_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string key_;
  std::string problem_;
};

/// A switch that a rule of its component chooses unless a file or the code sets it (the
/// controller's formulation, chosen by its mission: controller::bestFormulation). Precedence:
/// built-in default < the rule < a file that holds the key < code that assigns it. Reads as a
/// bool; assigning a bool sets it. Loading sets it only where the file holds its key, and an
/// unset switch is written (toYaml, config/*.yaml) as a comment line without a value, so that a
/// dump of the defaults, loaded again, still leaves the choice to the rule.
class DerivedFlag {
 public:
  DerivedFlag() = default;
  DerivedFlag& operator=(bool value) {
    value_ = value;
    set_ = true;
    return *this;
  }
  /// The switch's value: the setting, else the rule's last derive(), else false.
  operator bool() const { return value_; }  // implicit: it stands where a bool stood
  /// Whether a file or the code chose the value (then derive() leaves it).
  bool isSet() const { return set_; }
  /// The rule's value, taken unless the switch is set.
  void derive(bool rule) {
    if (!set_) value_ = rule;
  }

 private:
  bool value_ = false;
  bool set_ = false;
};

/// Reads one YAML mapping, tracking which keys were consumed so that `finish()` can reject the
/// rest.
class ParamReader {
 public:
  /// Parses `path`; throws ConfigError naming the file when it cannot be read or parsed.
  static ParamReader fromFile(const std::string& path);
  /// Parses YAML text; `source_name` stands in for the file name in messages, and `prefix` (the
  /// dotted key the text sits under in that file, e.g. "controller" for a scenario's section) is
  /// put before every key they name.
  static ParamReader fromString(const std::string& yaml, const std::string& source_name,
                                const std::string& prefix = "");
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
  /// List of strings with length range; when `allowed` is non-empty every element must be one
  /// of them.
  void read(const std::string& key, std::vector<std::string>& value,
            const std::vector<std::string>& allowed, std::size_t min_len = 0,
            std::size_t max_len = 1u << 20);
  /// Variable-length numeric list, with element range and length range.
  void read(const std::string& key, std::vector<double>& value, double min, double max,
            std::size_t min_len = 0, std::size_t max_len = 1u << 20);
  /// Variable-length integer list, with element range and length range.
  void read(const std::string& key, std::vector<int>& value, int min, int max,
            std::size_t min_len = 0, std::size_t max_len = 1u << 20);
  /// Quaternion given as [w, x, y, z]; must have norm within 1e-3 of one, is normalised (one
  /// within rounding of unit norm is kept as written, so that a written struct loads back to
  /// itself).
  void readQuaternion(const std::string& key, Eigen::Quaterniond& value);
  /// Angle given in degrees under `key` (which should end in `_deg`), stored in radians.
  void readDegrees(const std::string& key, double& value_rad, double min_deg, double max_deg);

  /// Nested mapping. Calls `fn(child)` when the key exists (then finishes the child).
  void section(const std::string& key, const std::function<void(ParamReader&)>& fn);
  /// Sequence of mappings; calls `fn(index, child)` for each element.
  void sequence(const std::string& key, const std::function<void(std::size_t, ParamReader&)>& fn);
  /// The YAML text of `key`'s value, consumed as it stands (a section that another component's
  /// loader reads); empty when the key is absent or null.
  std::string yamlText(const std::string& key);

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

/// Loads the fields a params struct declares in `visit` from `r` (section by section; checks run
/// where the struct places them). Does not call r.finish().
class FieldReader {
 public:
  explicit FieldReader(ParamReader& r) : r_(r) {}

  void field(const char* key, double& v, double min, double max, const char*) {
    r_.read(key, v, min, max);
  }
  void field(const char* key, int& v, int min, int max, const char*) { r_.read(key, v, min, max); }
  void field(const char* key, std::int64_t& v, std::int64_t min, std::int64_t max, const char*) {
    r_.read(key, v, min, max);
  }
  template <int N>
  void field(const char* key, Eigen::Matrix<double, N, 1>& v, double min, double max, const char*) {
    r_.read(key, v, min, max);
  }
  template <std::size_t N>
  void field(const char* key, std::array<double, N>& v, double min, double max, const char*) {
    std::vector<double> list(v.begin(), v.end());
    r_.read(key, list, min, max, N, N);
    for (std::size_t i = 0; i < N; ++i) v[i] = list[i];
  }
  void field(const char* key, std::vector<double>& v, double min, double max, const char*,
             std::size_t min_len = 0, std::size_t max_len = kMaxListLength) {
    r_.read(key, v, min, max, min_len, max_len);
  }
  void field(const char* key, std::vector<int>& v, int min, int max, const char*,
             std::size_t min_len = 0, std::size_t max_len = kMaxListLength) {
    r_.read(key, v, min, max, min_len, max_len);
  }
  /// A key that may be absent: set only when the file holds it (read with T's ranges).
  template <class T, class... Rest>
  void field(const char* key, std::optional<T>& v, const Rest&... rest) {
    if (!r_.has(key)) return;
    T value = v ? *v : T();
    field(key, value, rest...);
    v = value;
  }
  void flag(const char* key, bool& v, const char*) { r_.read(key, v); }
  /// Sets `v` only when the file holds `key`.
  void flag(const char* key, DerivedFlag& v, const char*, const char*) {
    if (!r_.has(key)) return;
    bool value = v;
    r_.read(key, value);
    v = value;
  }
  /// A switch the file left unset takes its rule's value (a loaded struct reads as it is used).
  void derive(DerivedFlag& v, bool rule) { v.derive(rule); }
  void choice(const char* key, std::string& v, const std::vector<std::string>& allowed,
              const char*) {
    r_.read(key, v, allowed);
  }
  /// A choice that may be absent: set only when the file holds it.
  void choice(const char* key, std::optional<std::string>& v,
              const std::vector<std::string>& allowed, const char* doc) {
    if (!r_.has(key)) return;
    std::string value = v ? *v : std::string();
    choice(key, value, allowed, doc);
    v = value;
  }
  void quaternion(const char* key, Eigen::Quaterniond& q, const char*) {
    r_.readQuaternion(key, q);
  }
  void quaternion(const char* key, std::optional<Eigen::Quaterniond>& q, const char* doc) {
    if (!r_.has(key)) return;
    Eigen::Quaterniond value = Eigen::Quaterniond::Identity();
    quaternion(key, value, doc);
    q = value;
  }
  void degrees(const char* key, double& rad, double min_deg, double max_deg, const char*) {
    r_.readDegrees(key, rad, min_deg, max_deg);
  }
  void degrees(const char* key, std::optional<double>& rad, double min_deg, double max_deg,
               const char* doc) {
    if (!r_.has(key)) return;
    double value = 0.0;
    degrees(key, value, min_deg, max_deg, doc);
    rad = value;
  }
  template <class S>
  void section(const char* key, S& s, const char*) {
    r_.section(key, [&s](ParamReader& child) {
      FieldReader sub(child);
      s.visit(sub);
    });
  }
  void check(const std::string& key, bool ok, const std::string& problem) {
    if (!ok) r_.fail(key, problem);
  }
  template <int N>
  void normalise(Eigen::Matrix<double, N, 1>& v) {
    v.normalize();
  }

  static constexpr std::size_t kMaxListLength = 1u << 20;

 private:
  ParamReader& r_;
};

/// Checks the fields of a params struct built in code against the ranges its `visit` declares;
/// throws ConfigError "<source>: key '<a.b>': <problem>" with the same problems as loading.
class FieldValidator {
 public:
  explicit FieldValidator(std::string source, std::string prefix = "")
      : source_(std::move(source)), prefix_(std::move(prefix)) {}

  void field(const char* key, const double& v, double min, double max, const char*);
  void field(const char* key, const int& v, int min, int max, const char*);
  void field(const char* key, const std::int64_t& v, std::int64_t min, std::int64_t max,
             const char*);
  template <int N>
  void field(const char* key, const Eigen::Matrix<double, N, 1>& v, double min, double max,
             const char*) {
    elements(key, v.data(), N, min, max, N, N);
  }
  template <std::size_t N>
  void field(const char* key, const std::array<double, N>& v, double min, double max, const char*) {
    elements(key, v.data(), N, min, max, N, N);
  }
  void field(const char* key, const std::vector<double>& v, double min, double max, const char*,
             std::size_t min_len = 0, std::size_t max_len = FieldReader::kMaxListLength) {
    elements(key, v.data(), v.size(), min, max, min_len, max_len);
  }
  void field(const char* key, const std::vector<int>& v, int min, int max, const char*,
             std::size_t min_len = 0, std::size_t max_len = FieldReader::kMaxListLength);
  /// An optional key: checked when set.
  template <class T, class... Rest>
  void field(const char* key, const std::optional<T>& v, const Rest&... rest) {
    if (v) field(key, *v, rest...);
  }
  void flag(const char*, const bool&, const char*) {}
  void flag(const char*, const DerivedFlag&, const char*, const char*) {}
  void derive(const DerivedFlag&, bool) {}
  void choice(const char* key, const std::string& v, const std::vector<std::string>& allowed,
              const char*);
  void choice(const char* key, const std::optional<std::string>& v,
              const std::vector<std::string>& allowed, const char* doc) {
    if (v) choice(key, *v, allowed, doc);
  }
  void quaternion(const char* key, const Eigen::Quaterniond& q, const char*);
  void quaternion(const char* key, const std::optional<Eigen::Quaterniond>& q, const char* doc) {
    if (q) quaternion(key, *q, doc);
  }
  void degrees(const char* key, const double& rad, double min_deg, double max_deg, const char*);
  void degrees(const char* key, const std::optional<double>& rad, double min_deg, double max_deg,
               const char* doc) {
    if (rad) degrees(key, *rad, min_deg, max_deg, doc);
  }
  template <class S>
  void section(const char* key, S& s, const char*) {
    FieldValidator sub(source_, qualified(key));
    s.visit(sub);
  }
  void check(const std::string& key, bool ok, const std::string& problem) const {
    if (!ok) fail(key, problem);
  }
  /// A direction built in code is used as given (consumers normalise it); nothing to check.
  template <int N>
  void normalise(const Eigen::Matrix<double, N, 1>&) {}

 private:
  std::string qualified(const std::string& key) const;
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const;
  void elements(const char* key, const double* v, std::size_t n, double min, double max,
                std::size_t min_len, std::size_t max_len) const;

  std::string source_;
  std::string prefix_;
};

/// Writes a params struct as YAML, one `key: value  # description, range` line per field, nested
/// sections indented by two spaces. Numbers are written with the fewest digits that read back to
/// the same double, so a written struct loads back to itself.
class YamlWriter {
 public:
  explicit YamlWriter(int indent = 0) : indent_(indent) {}

  void field(const char* key, const double& v, double min, double max, const char* doc);
  void field(const char* key, const int& v, int min, int max, const char* doc);
  void field(const char* key, const std::int64_t& v, std::int64_t min, std::int64_t max,
             const char* doc);
  template <int N>
  void field(const char* key, const Eigen::Matrix<double, N, 1>& v, double min, double max,
             const char* doc) {
    numbers(key, std::vector<double>(v.data(), v.data() + N), min, max, doc, N, N);
  }
  template <std::size_t N>
  void field(const char* key, const std::array<double, N>& v, double min, double max,
             const char* doc) {
    numbers(key, std::vector<double>(v.begin(), v.end()), min, max, doc, N, N);
  }
  void field(const char* key, const std::vector<double>& v, double min, double max, const char* doc,
             std::size_t min_len = 0, std::size_t max_len = FieldReader::kMaxListLength) {
    numbers(key, v, min, max, doc, min_len, max_len);
  }
  void field(const char* key, const std::vector<int>& v, int min, int max, const char* doc,
             std::size_t min_len = 0, std::size_t max_len = FieldReader::kMaxListLength);
  /// An optional key: written when set, left out otherwise.
  template <class T, class... Rest>
  void field(const char* key, const std::optional<T>& v, const Rest&... rest) {
    if (v) field(key, *v, rest...);
  }
  void flag(const char* key, const bool& v, const char* doc);
  /// A set switch as a flag; an unset one as comment lines: `doc`, then the key with `unset_doc`
  /// (what chooses it) and no value.
  void flag(const char* key, const DerivedFlag& v, const char* doc, const char* unset_doc);
  void derive(const DerivedFlag&, bool) {}
  void choice(const char* key, const std::string& v, const std::vector<std::string>& allowed,
              const char* doc);
  void choice(const char* key, const std::optional<std::string>& v,
              const std::vector<std::string>& allowed, const char* doc) {
    if (v) choice(key, *v, allowed, doc);
  }
  void quaternion(const char* key, const Eigen::Quaterniond& q, const char* doc);
  void quaternion(const char* key, const std::optional<Eigen::Quaterniond>& q, const char* doc) {
    if (q) quaternion(key, *q, doc);
  }
  void degrees(const char* key, const double& rad, double min_deg, double max_deg, const char* doc);
  void degrees(const char* key, const std::optional<double>& rad, double min_deg, double max_deg,
               const char* doc) {
    if (rad) degrees(key, *rad, min_deg, max_deg, doc);
  }
  /// A section with nothing to write (every key of it optional and unset) is left out.
  template <class S>
  void section(const char* key, S& s, const char* doc) {
    YamlWriter sub(indent_ + 2);
    s.visit(sub);
    if (sub.text().empty()) return;
    sectionText(key, doc, sub.text());
  }
  void check(const std::string&, bool, const std::string&) {}
  template <int N>
  void normalise(const Eigen::Matrix<double, N, 1>&) {}

  const std::string& text() const { return text_; }

 private:
  void line(const std::string& key, const std::string& value, const std::string& doc,
            const std::string& allowed);
  void numbers(const char* key, const std::vector<double>& v, double min, double max,
               const char* doc, std::size_t min_len, std::size_t max_len);
  void sectionText(const char* key, const char* doc, const std::string& body);

  int indent_;
  std::string text_;
};

/// Fills `p` from `r` as `p.visit` declares (structs that still have a hand-written
/// `load(ParamReader&)` are loaded by it).
template <class Params>
void readFields(ParamReader& r, Params& p) {
  FieldReader v(r);
  p.visit(v);
}

/// Throws ConfigError naming `source`, the dotted key and the allowed range when a field of `p`
/// (a struct built in code) is outside what its `visit` declares or a cross-field check fails.
template <class Params>
void validate(const Params& p, const std::string& source) {
  Params copy = p;  // visit is one non-const list for every visitor; validation only reads
  FieldValidator v(source);
  copy.visit(v);
}

/// `p` after `p.validate()`: validates params built in code in a constructor's first member
/// initialiser, before any member is built from them.
template <class Params>
const Params& validated(const Params& p) {
  p.validate();
  return p;
}

/// The YAML text of `p`: every key with its value and a comment giving description and range.
template <class Params>
std::string toYaml(const Params& p) {
  Params copy = p;
  YamlWriter w;
  copy.visit(w);
  return w.text();
}

namespace detail {
template <class P, class = void>
struct HasVisit : std::false_type {};
template <class P>
struct HasVisit<P, std::void_t<decltype(std::declval<P&>().visit(std::declval<FieldReader&>()))>>
    : std::true_type {};

template <class Params>
void load(ParamReader& r, Params& p) {
  if constexpr (HasVisit<Params>::value) {
    readFields(r, p);
  } else {
    p.load(r);
  }
}
}  // namespace detail

/// Loads `params` from `path` (or keeps defaults when `path` is empty), then rejects unknown keys.
template <class Params>
Params loadParams(const std::string& path) {
  Params p;
  ParamReader r = path.empty() ? ParamReader::empty() : ParamReader::fromFile(path);
  detail::load(r, p);
  r.finish();
  return p;
}

/// Loads params from a YAML string (tests).
template <class Params>
Params loadParamsFromString(const std::string& yaml, const std::string& name = "<string>") {
  Params p;
  ParamReader r = ParamReader::fromString(yaml, name);
  detail::load(r, p);
  r.finish();
  return p;
}

/// `base` with the keys `r` holds loaded over it, then unknown keys rejected: a key the file does
/// not hold keeps base's value (a DerivedFlag base left unset stays unset), and the struct's
/// checks run on the result. Files stack this way in order of precedence.
template <class Params>
Params overlayParams(Params base, ParamReader& r) {
  detail::load(r, base);
  r.finish();
  return base;
}

/// overlayParams from the file at `path`; `base` unchanged when `path` is empty.
template <class Params>
Params overlayParams(Params base, const std::string& path) {
  if (path.empty()) return base;
  ParamReader r = ParamReader::fromFile(path);
  return overlayParams(std::move(base), r);
}

/// overlayParams from YAML text; messages name `name` and put `prefix` before the keys (the
/// dotted key the text sits under in that file).
template <class Params>
Params overlayParamsFromString(Params base, const std::string& yaml, const std::string& name,
                               const std::string& prefix = "") {
  ParamReader r = ParamReader::fromString(yaml, name, prefix);
  return overlayParams(std::move(base), r);
}

/// The dotted key of every value in the YAML mapping `yaml` that is not itself a mapping (lists
/// and scalars are values): the keys a file sets, e.g. {"camera_mount.q_bc", "ocp.q_p"} for
/// `{camera_mount: {q_bc: [...]}, ocp: {q_p: 1}}`. Throws ConfigError naming `source_name` when
/// the text is not a mapping.
std::vector<std::string> leafKeys(const std::string& yaml, const std::string& source_name);

/// True when dotted keys `a` and `b` name the same value or one holds the other
/// ("camera_mount" and "camera_mount.q_bc"; not "camera" and "camera_mount").
bool keysOverlap(const std::string& a, const std::string& b);

/// The value at dotted `key` of the YAML mapping `yaml` as flow YAML text ("[1, 0, 0, 0]",
/// "16.0"), or nullopt when the mapping does not hold it.
std::optional<std::string> valueAt(const std::string& yaml, const std::string& key);

/// The shortest decimal text that reads back to exactly `v` (what YamlWriter writes), so that a
/// value passed on as YAML text arrives bit for bit.
std::string numberText(double v);

/// Runs `body`; a ConfigError prints "config error: <what>" to stderr and returns 2.
/// Other exceptions print and return 1. Used by every binary's main().
int runOrExit2(const std::function<int()>& body);

}  // namespace pcvpc::params
