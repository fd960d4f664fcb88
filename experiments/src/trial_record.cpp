#include "pcvpc/experiments/trial_record.hpp"

#include <cstdint>
#include <cstring>
#include <optional>
#include <type_traits>
#include <utility>

#include "pcvpc/params/params.hpp"

namespace pcvpc::experiments {

using evaluation::FlightEvaluator;
using evaluation::FlightSummary;
using evaluation::TrackPoint;

namespace {

constexpr char kRecordMagic[] = "PCVPC-TRIAL-RECORD";
constexpr std::uint32_t kRecordVersion = 4;
constexpr std::uint32_t kByteOrderMark = 0x01020304u;

class RecordWriter {
 public:
  template <class T>
  void put(T v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const char*>(&v);
    buf_.append(p, sizeof(T));
  }
  void str(const std::string& s) {
    put<std::uint64_t>(s.size());
    buf_ += s;
  }
  void vec(const model::Vec3& v) {
    for (int k = 0; k < 3; ++k) put(v[k]);
  }
  const std::string& bytes() const { return buf_; }

 private:
  std::string buf_;
};

class RecordReader {
 public:
  RecordReader(std::string bytes, std::string path)
      : buf_(std::move(bytes)), path_(std::move(path)) {}
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    need(sizeof(T));
    T v;
    std::memcpy(&v, buf_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  std::string str() {
    const std::size_t n = count(1);
    std::string s = buf_.substr(at_, n);
    at_ += n;
    return s;
  }
  model::Vec3 vec() {
    model::Vec3 v;
    for (int k = 0; k < 3; ++k) v[k] = get<double>();
    return v;
  }
  /// A length read from the record, checked against the bytes left (`item` bytes each).
  std::size_t count(std::size_t item) {
    const auto n = get<std::uint64_t>();
    if (item > 0 && n > (buf_.size() - at_) / item) fail("length beyond the end of the file");
    return static_cast<std::size_t>(n);
  }
  bool atEnd() const { return at_ == buf_.size(); }
  [[noreturn]] void fail(const std::string& why) const {
    throw params::ConfigError("'" + path_ + "' is not a readable trial record: " + why);
  }

 private:
  void need(std::size_t n) const {
    if (buf_.size() - at_ < n) fail("truncated");
  }
  std::string buf_, path_;
  std::size_t at_ = 0;
};

// The FlightSummary fields, in one list for writing and reading (every field of the struct).
template <class F>
void summaryFields(FlightSummary& s, F&& f) {
  f(s.scenario);
  f(s.kind);
  f(s.success);
  f(s.reason);
  f(s.duration_s);
  f(s.time_to_converge_s);
  f(s.average_speed_mps);
  f(s.final_position_error_m);
  f(s.tracking_rmse_m);
  f(s.tracking_max_m);
  f(s.gates);
  f(s.gates_inside);
  f(s.crossings);
  f(s.course_time_s);
  f(s.blind_s_max);
  f(s.max_altitude_change_m);
  f(s.min_plan_fov_margin);
  f(s.min_true_fov_margin);
  f(s.max_true_fov_violation);
  f(s.tag_lost_total_s);
  f(s.tag_lost_longest_s);
  f(s.judged_tag_lost_longest_s);
  f(s.frames);
  f(s.detections);
  f(s.solve_p50_ms);
  f(s.solve_p99_ms);
  f(s.solve_max_ms);
  f(s.solver_failures);
  f(s.failsafe_commands);
  f(s.max_tilt_deg);
  f(s.mean_abs_s);
  f(s.sim_state);
  f(s.sim_reason);
}

// The TrackPoint fields, likewise.
template <class F>
void trackFields(TrackPoint& p, F&& f) {
  f(p.t_s);
  f(p.p_w);
  f(p.v_w);
  f(p.q_wb);
  f(p.yaw_rad);
  f(p.s_x);
  f(p.s_y);
  f(p.d);
  f(p.in_view);
  f(p.has_ref);
  f(p.p_ref_w);
  f(p.tracking_error_m);
  f(p.mission_time_s);
}

struct PutField {
  RecordWriter& w;
  void operator()(const std::string& s) const { w.str(s); }
  void operator()(const model::Vec3& v) const { w.vec(v); }
  void operator()(const model::Quat& q) const {
    for (double c : {q.w(), q.x(), q.y(), q.z()}) w.put(c);
  }
  void operator()(bool b) const { w.put<std::uint8_t>(b ? 1 : 0); }
  void operator()(int v) const { w.put<std::int32_t>(v); }
  void operator()(double v) const { w.put(v); }
  /// A presence byte, then the value when there is one.
  void operator()(const std::optional<double>& v) const {
    (*this)(v.has_value());
    if (v) w.put(*v);
  }
  void operator()(evaluation::MissionKind k) const { w.put<std::int32_t>(static_cast<int>(k)); }
  void operator()(const std::vector<evaluation::GateCrossing>& crossings) const {
    w.put<std::uint64_t>(crossings.size());
    for (const evaluation::GateCrossing& c : crossings) {
      for (double v : {c.t_s, c.at_l.x(), c.at_l.y(), c.margin_m}) w.put(v);
      (*this)(c.inside);
    }
  }
};

struct GetField {
  RecordReader& r;
  void operator()(std::string& s) const { s = r.str(); }
  void operator()(model::Vec3& v) const { v = r.vec(); }
  void operator()(model::Quat& q) const {
    const double w = r.get<double>(), x = r.get<double>(), y = r.get<double>(), z = r.get<double>();
    q = model::Quat(w, x, y, z);
  }
  void operator()(bool& b) const { b = r.get<std::uint8_t>() != 0; }
  void operator()(int& v) const { v = r.get<std::int32_t>(); }
  void operator()(double& v) const { v = r.get<double>(); }
  void operator()(std::optional<double>& v) const {
    bool present = false;
    (*this)(present);
    v.reset();
    if (present) v = r.get<double>();
  }
  void operator()(evaluation::MissionKind& k) const {
    const auto v = r.get<std::int32_t>();
    if (v < 0 || v > static_cast<int>(evaluation::MissionKind::kOrbit))
      r.fail("unknown mission kind");
    k = static_cast<evaluation::MissionKind>(v);
  }
  void operator()(std::vector<evaluation::GateCrossing>& crossings) const {
    crossings.resize(r.count(4 * sizeof(double) + 1));
    for (evaluation::GateCrossing& c : crossings) {
      c.t_s = r.get<double>();
      c.at_l.x() = r.get<double>();
      c.at_l.y() = r.get<double>();
      c.margin_m = r.get<double>();
      (*this)(c.inside);
    }
  }
};

}  // namespace

/// A stop's fields in record order (runner::StopRecord).
template <class S, class F>
void stopFields(S& st, const F& f) {
  f(st.entry_s);
  f(st.entry_by);
  f(st.entry_p_w);
  f(st.entry_speed_mps);
  f(st.touched_down);
  f(st.touchdown_s);
  f(st.touchdown_p_w);
  f(st.touchdown_horizontal_mps);
  f(st.touchdown_vertical_mps);
  f(st.touchdown_tilt_deg);
  f(st.drift_m);
  f(st.max_tilt_after_entry_deg);
  f(st.landing_phase_s);
  f(st.min_altitude_before_landing_m);
  f(st.descent_announced);
  f(st.resumed);
  f(st.resume_s);
}

std::string trialRecordBytes(const std::string& fingerprint, std::size_t index,
                             const runner::TrialOutcome& o, const KeptData& kept) {
  RecordWriter w;
  const PutField put{w};
  w.str(kRecordMagic);
  w.put(kRecordVersion);
  w.put(kByteOrderMark);
  w.str(fingerprint);
  w.put<std::uint64_t>(index);
  FlightSummary s = o.summary;
  summaryFields(s, put);
  w.put(o.sim_time_s);
  w.put(o.wall_time_s);
  w.put<std::int64_t>(o.controller_solves);
  w.put<std::int32_t>(o.restarts);
  w.put<std::int64_t>(o.flood_messages);
  put(o.touchdown.has_value());
  if (o.touchdown) {
    w.put(o.touchdown->t_s);
    w.put(o.touchdown->speed_mps);
    w.put(o.touchdown->tilt_deg);
    put(o.touchdown->crash);
  }
  w.put<std::uint64_t>(o.stops.size());
  for (const runner::StopRecord& st : o.stops) stopFields(st, put);
  put(o.lateness_s.has_value());
  if (o.lateness_s) w.put(*o.lateness_s);
  const std::vector<TrackPoint> none;
  const auto& track = o.evaluator ? o.evaluator->track() : none;
  w.put<std::uint64_t>(track.size());
  for (TrackPoint p : track) trackFields(p, put);
  const std::vector<FlightEvaluator::FeaturePoint> no_features;
  const auto& features = o.evaluator ? o.evaluator->features() : no_features;
  w.put<std::uint64_t>(features.size());
  for (const auto& f : features) {
    for (double v : {f.t_s, f.s_x, f.s_y, f.d}) w.put(v);
  }
  w.put<std::uint64_t>(kept.size());
  for (const auto& row : kept) {
    w.put<std::uint64_t>(row.size());
    for (double v : row) w.put(v);
  }
  return w.bytes();
}

namespace {

/// The header: magic, version, byte order, fingerprint, index.
void readHead(RecordReader& r, TrialRecord* out) {
  if (r.str() != kRecordMagic) r.fail("no record header");
  if (r.get<std::uint32_t>() != kRecordVersion) r.fail("another record version");
  if (r.get<std::uint32_t>() != kByteOrderMark) r.fail("written with the other byte order");
  out->fingerprint = r.str();
  out->index = static_cast<std::size_t>(r.get<std::uint64_t>());
}

/// The rest of a record after its header: the outcome without its evaluator, the evaluator's
/// track and detections, and the kept data.
void readBody(RecordReader& r, TrialRecord* out) {
  runner::TrialOutcome* o = &out->outcome;
  std::vector<TrackPoint>* track = &out->track;
  std::vector<FlightEvaluator::FeaturePoint>* features = &out->features;
  KeptData* kept = &out->kept;
  const GetField get{r};
  summaryFields(o->summary, get);
  o->sim_time_s = r.get<double>();
  o->wall_time_s = r.get<double>();
  o->controller_solves = r.get<std::int64_t>();
  o->restarts = r.get<std::int32_t>();
  o->flood_messages = static_cast<long>(r.get<std::int64_t>());
  bool touchdown = false;
  get(touchdown);
  if (touchdown) {
    runner::Touchdown t;
    t.t_s = r.get<double>();
    t.speed_mps = r.get<double>();
    t.tilt_deg = r.get<double>();
    get(t.crash);
    o->touchdown = t;
  }
  o->stops.resize(r.count(sizeof(double)));
  for (runner::StopRecord& st : o->stops) stopFields(st, get);
  bool lateness = false;
  get(lateness);
  if (lateness) o->lateness_s = r.get<double>();
  track->resize(r.count(sizeof(double)));
  for (TrackPoint& p : *track) trackFields(p, get);
  features->resize(r.count(4 * sizeof(double)));
  for (auto& f : *features) {
    f.t_s = r.get<double>();
    f.s_x = r.get<double>();
    f.s_y = r.get<double>();
    f.d = r.get<double>();
  }
  kept->resize(r.count(sizeof(std::uint64_t)));
  for (auto& row : *kept) {
    row.resize(r.count(sizeof(double)));
    for (double& v : row) v = r.get<double>();
  }
  if (!r.atEnd()) r.fail("bytes after the record");
}

}  // namespace

TrialRecord readTrialRecordHead(const std::string& bytes, const std::string& source) {
  RecordReader r(bytes, source);
  TrialRecord out;
  readHead(r, &out);
  return out;
}

TrialRecord readTrialRecord(const std::string& bytes, const std::string& source) {
  RecordReader r(bytes, source);
  TrialRecord out;
  readHead(r, &out);
  readBody(r, &out);
  return out;
}

}  // namespace pcvpc::experiments
