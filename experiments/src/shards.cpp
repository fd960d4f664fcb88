#include "pcvpc/experiments/shards.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <type_traits>

#include "pcvpc/params/params.hpp"
#include "pcvpc/sim/scenario.hpp"

namespace pcvpc::experiments {
namespace {

namespace fs = std::filesystem;
using params::ConfigError;

constexpr char kRecordMagic[] = "PCVPC-TRIAL-RECORD";
constexpr std::uint32_t kRecordVersion = 1;
constexpr std::uint32_t kByteOrderMark = 0x01020304u;

std::string readText(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ConfigError("cannot read '" + path + "'");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// The first `n` bytes of a file (a record's header).
std::string readPrefix(const std::string& path, std::size_t n) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ConfigError("cannot read '" + path + "'");
  std::string s(n, '\0');
  f.read(s.data(), static_cast<std::streamsize>(n));
  s.resize(static_cast<std::size_t>(f.gcount()));
  return s;
}

/// FNV-1a, 64 bit.
std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string hex64(std::uint64_t v) {
  char b[17];
  std::snprintf(b, sizeof b, "%016" PRIx64, v);
  return b;
}

/// A double as text that reads back to the same value (17 significant digits).
std::string exact(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

// --- Trial records: every number as its bytes ---------------------------------------------------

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
    throw ConfigError("merge: '" + path_ + "' is not a readable trial record: " + why);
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
  f(s.success);
  f(s.reason);
  f(s.duration_s);
  f(s.time_to_converge_s);
  f(s.average_speed_mps);
  f(s.final_position_error_m);
  f(s.tracking_rmse_m);
  f(s.tracking_max_m);
  f(s.max_altitude_change_m);
  f(s.min_plan_fov_margin);
  f(s.min_true_fov_margin);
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
};

std::string recordBytes(const std::string& fingerprint, std::size_t index,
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

/// A record's header: the fingerprint and the trial index.
struct RecordHead {
  std::string fingerprint;
  std::size_t index = 0;
};

RecordHead readHead(RecordReader& r) {
  if (r.str() != kRecordMagic) r.fail("no record header");
  if (r.get<std::uint32_t>() != kRecordVersion) r.fail("another record version");
  if (r.get<std::uint32_t>() != kByteOrderMark) r.fail("written with the other byte order");
  RecordHead h;
  h.fingerprint = r.str();
  h.index = static_cast<std::size_t>(r.get<std::uint64_t>());
  return h;
}

/// The rest of a record after its header: the outcome without its evaluator, the evaluator's
/// track and detections, and the kept data.
void readBody(RecordReader& r, runner::TrialOutcome* o, std::vector<TrackPoint>* track,
              std::vector<FlightEvaluator::FeaturePoint>* features, KeptData* kept) {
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

std::string recordName(std::size_t index) {
  char b[32];
  std::snprintf(b, sizeof b, "%06zu.trial", index);
  return b;
}

// --- Manifests -----------------------------------------------------------------------------------

/// What shard.yaml says.
struct Manifest {
  std::string dir;  ///< the shard directory, as given
  std::string experiment, fingerprint;
  ShardSpec shard;
  std::size_t campaign_trials = 0;
  double wall_s = 0;
  int jobs = 1;
  ExperimentOptions options;  ///< the options that define the trials (config_path: the copy)
};

/// A scenario given as a file is recorded by its absolute path, so a merge from another
/// directory finds it; names of config/scenarios/ stay names.
std::string scenarioForMerge(const std::string& s) {
  const std::string path = sim::scenarioPath(s);
  return path == s && fs::exists(s) ? fs::absolute(s).lexically_normal().string() : s;
}

void writeManifest(const std::string& path, const Manifest& m) {
  YAML::Emitter e;
  e << YAML::BeginMap;
  e << YAML::Key << "experiment" << YAML::Value << m.experiment;
  e << YAML::Key << "shard" << YAML::Value << m.shard.index;
  e << YAML::Key << "shards" << YAML::Value << m.shard.count;
  e << YAML::Key << "fingerprint" << YAML::Value << YAML::DoubleQuoted << m.fingerprint;
  e << YAML::Key << "campaign_trials" << YAML::Value << m.campaign_trials;
  e << YAML::Key << "wall_time_s" << YAML::Value << exact(m.wall_s);
  e << YAML::Key << "jobs" << YAML::Value << m.jobs;
  e << YAML::Key << "options" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "trials" << YAML::Value << m.options.trials;
  e << YAML::Key << "seed" << YAML::Value << m.options.seed;
  e << YAML::Key << "quick" << YAML::Value << m.options.quick;
  e << YAML::Key << "speeds" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (double v : m.options.speeds) e << exact(v);
  e << YAML::EndSeq;
  e << YAML::Key << "scenarios" << YAML::Value << YAML::BeginSeq;
  for (const auto& s : m.options.scenarios) e << YAML::DoubleQuoted << scenarioForMerge(s);
  e << YAML::EndSeq;
  e << YAML::Key << "config" << YAML::Value << YAML::DoubleQuoted
    << (m.options.config_path.empty() ? "" : "config.yaml");
  e << YAML::EndMap << YAML::EndMap;
  std::ofstream f(path);
  f << "# A shard of a pcvpc_experiment campaign; merge with `pcvpc_experiment merge DIR...`.\n"
    << e.c_str() << "\n";
}

Manifest readManifest(const std::string& dir) {
  const std::string path = (fs::path(dir) / "shard.yaml").string();
  if (!fs::exists(path)) {
    throw ConfigError("merge: '" + dir +
                      "' is not a finished shard directory (no shard.yaml; was it written by "
                      "pcvpc_experiment NAME --shard I/N --out DIR?)");
  }
  Manifest m;
  m.dir = dir;
  try {
    const YAML::Node y = YAML::LoadFile(path);
    m.experiment = y["experiment"].as<std::string>();
    m.shard.index = y["shard"].as<int>();
    m.shard.count = y["shards"].as<int>();
    m.fingerprint = y["fingerprint"].as<std::string>();
    m.campaign_trials = y["campaign_trials"].as<std::size_t>();
    m.wall_s = std::strtod(y["wall_time_s"].as<std::string>().c_str(), nullptr);
    m.jobs = y["jobs"].as<int>();
    const YAML::Node o = y["options"];
    m.options.trials = o["trials"].as<int>();
    m.options.seed = o["seed"].as<std::uint64_t>();
    m.options.quick = o["quick"].as<bool>();
    for (const auto& v : o["speeds"])
      m.options.speeds.push_back(std::strtod(v.as<std::string>().c_str(), nullptr));
    for (const auto& s : o["scenarios"]) m.options.scenarios.push_back(s.as<std::string>());
    const std::string config = o["config"].as<std::string>();
    if (!config.empty()) m.options.config_path = (fs::path(dir) / config).string();
  } catch (const YAML::Exception& e) {
    throw ConfigError("merge: '" + path + "' is not a shard manifest: " + e.what());
  }
  if (m.shard.count < 1 || m.shard.index < 0 || m.shard.index >= m.shard.count) {
    throw ConfigError("merge: '" + path + "': shard " + std::to_string(m.shard.index) + " of " +
                      std::to_string(m.shard.count) + " is out of range");
  }
  return m;
}

/// "0, 3, 6" of at most 20 indices, then "… (K in all)".
std::string indexList(const std::vector<std::size_t>& v) {
  std::string s;
  for (std::size_t k = 0; k < v.size() && k < 20; ++k) s += (k ? ", " : "") + std::to_string(v[k]);
  if (v.size() > 20) s += ", … (" + std::to_string(v.size()) + " in all)";
  return s;
}

/// All manifests of one campaign: same experiment, shard count and fingerprint, else a
/// ConfigError naming the directories that differ from the first.
void checkOneCampaign(const std::vector<Manifest>& ms) {
  const Manifest& a = ms.front();
  for (const Manifest& b : ms) {
    if (b.experiment != a.experiment) {
      throw ConfigError("merge: shards of different experiments: '" + a.dir + "' holds " +
                        a.experiment + ", '" + b.dir + "' holds " + b.experiment);
    }
    if (b.shard.count != a.shard.count) {
      throw ConfigError("merge: different shard counts: '" + a.dir + "' is shard " +
                        std::to_string(a.shard.index) + " of " + std::to_string(a.shard.count) +
                        ", '" + b.dir + "' shard " + std::to_string(b.shard.index) + " of " +
                        std::to_string(b.shard.count));
    }
    if (b.fingerprint != a.fingerprint) {
      throw ConfigError("merge: shards of different " + a.experiment + " campaigns (fingerprint " +
                        a.fingerprint + " in '" + a.dir + "', " + b.fingerprint + " in '" + b.dir +
                        "'): they were run with different trials, seed, --quick, speeds, "
                        "scenarios or config");
    }
  }
}

/// Where each trial's record is: trial index → the record files holding it.
std::map<std::size_t, std::vector<std::string>> findRecords(const std::vector<Manifest>& ms) {
  std::map<std::size_t, std::vector<std::string>> at;
  for (const Manifest& m : ms) {
    const fs::path dir = fs::path(m.dir) / "trials";
    if (!fs::is_directory(dir)) continue;
    std::vector<fs::path> files;
    for (const auto& f : fs::directory_iterator(dir)) {
      if (f.path().extension() == ".trial") files.push_back(f.path());
    }
    std::sort(files.begin(), files.end());
    for (const fs::path& f : files) {
      RecordReader r(readPrefix(f.string(), 256), f.string());
      const RecordHead h = readHead(r);
      if (h.fingerprint != m.fingerprint) r.fail("from another campaign (fingerprint)");
      if (h.index >= m.campaign_trials || !m.shard.holds(h.index)) {
        r.fail("trial " + std::to_string(h.index) + " does not belong to shard " +
               std::to_string(m.shard.index) + " of " + std::to_string(m.shard.count) + " of " +
               std::to_string(m.campaign_trials) + " trials");
      }
      at[h.index].push_back(f.string());
    }
  }
  return at;
}

/// Every trial exactly once, else a ConfigError naming the missing trials (and the shards that
/// should hold them) or the duplicated ones (and the files holding them).
void checkComplete(const std::map<std::size_t, std::vector<std::string>>& at,
                   const Manifest& first) {
  std::vector<std::size_t> missing, twice;
  std::map<int, std::vector<std::size_t>> missing_by_shard;
  std::string where;
  for (std::size_t i = 0; i < first.campaign_trials; ++i) {
    const auto it = at.find(i);
    if (it == at.end()) {
      missing.push_back(i);
      missing_by_shard[static_cast<int>(i % static_cast<std::size_t>(first.shard.count))].push_back(
          i);
    } else if (it->second.size() > 1) {
      twice.push_back(i);
      if (twice.size() <= 5) {
        where += "; trial " + std::to_string(i) + " in";
        for (const auto& f : it->second) where += " '" + f + "'";
      }
    }
  }
  const std::string campaign = first.experiment + " (" + std::to_string(first.campaign_trials) +
                               " trials, " + std::to_string(first.shard.count) + " shards)";
  if (!twice.empty()) {
    throw ConfigError("merge: trials " + indexList(twice) +
                      " appear more than once (the same shard given twice?) in " + campaign +
                      where);
  }
  if (!missing.empty()) {
    std::string shards;
    for (const auto& [s, v] : missing_by_shard)
      shards += (shards.empty() ? "" : ", ") + std::to_string(s) + "/" +
                std::to_string(first.shard.count);
    throw ConfigError("merge: trials " + indexList(missing) + " of " + campaign +
                      " are missing: no directory given holds them (shard " + shards + ")");
  }
}

}  // namespace

std::string campaignFingerprint(const std::string& name, const ExperimentOptions& opt,
                                std::size_t campaign_trials) {
  std::ostringstream t;
  t << "experiment " << name << "\ncampaign_trials " << campaign_trials << "\ntrials " << opt.trials
    << "\nseed " << opt.seed << "\nquick " << opt.quick << "\nspeeds";
  for (double v : opt.speeds) t << " " << exact(v);
  for (const auto& s : opt.scenarios) {
    const std::string path = sim::scenarioPath(s);
    t << "\nscenario " << fs::path(s).filename().string() << " "
      << (fs::exists(path) ? hex64(fnv1a(readText(path))) : "-");
  }
  t << "\nconfig " << (opt.config_path.empty() ? "-" : hex64(fnv1a(readText(opt.config_path))))
    << "\n";
  return hex64(fnv1a(t.str()));
}

void writeShard(const Experiment& experiment, const Campaign& campaign,
                const ExperimentOptions& opt, int jobs) {
  const ShardSpec shard = *opt.shard;
  const fs::path dir = fs::absolute(opt.out_dir).lexically_normal();
  fs::create_directories(dir);
  fs::remove(dir / "shard.yaml");
  fs::remove_all(dir / "trials");
  fs::remove(dir / "config.yaml");
  fs::create_directories(dir / "trials");
  std::vector<std::size_t> mine;
  for (std::size_t i = 0; i < campaign.size; ++i) {
    if (shard.holds(i)) mine.push_back(i);
  }
  const std::string label =
      experiment.name + " shard " + std::to_string(shard.index) + "/" + std::to_string(shard.count);
  const CampaignResults r = flyTrials(campaign, mine, jobs, label);

  Manifest m;
  m.experiment = experiment.name;
  m.shard = shard;
  m.campaign_trials = campaign.size;
  m.fingerprint = campaignFingerprint(experiment.name, opt, campaign.size);
  m.wall_s = r.wall_s;
  m.jobs = jobs;
  m.options = opt;
  for (std::size_t k = 0; k < mine.size(); ++k) {
    std::ofstream f(dir / "trials" / recordName(mine[k]), std::ios::binary);
    f << recordBytes(m.fingerprint, mine[k], r.outcomes[k], r.kept[k]);
    if (!f) throw std::runtime_error("cannot write " + (dir / "trials").string());
  }
  if (!opt.config_path.empty()) fs::copy_file(opt.config_path, dir / "config.yaml");
  writeManifest((dir / "shard.yaml").string(), m);  // last: the shard is complete
  std::cout << label << ": " << mine.size() << " of " << campaign.size << " trials written to "
            << dir.string() << std::endl;
}

int mergeShards(const std::vector<std::string>& shard_dirs, const std::string& out_dir,
                const std::string& data_dir) {
  if (shard_dirs.empty()) throw ConfigError("merge: no shard directories given");
  std::vector<Manifest> ms;
  for (const auto& d : shard_dirs) ms.push_back(readManifest(d));
  checkOneCampaign(ms);
  const Manifest& first = ms.front();
  const Experiment* e = findExperiment(first.experiment);
  if (!e) throw ConfigError("merge: unknown experiment '" + first.experiment + "'");

  ExperimentOptions opt = first.options;
  opt.out_dir = out_dir;
  opt.data_dir = data_dir;
  opt.stack = params::loadParams<runner::StackParams>(opt.config_path);
  const Campaign campaign = e->campaign(opt);
  const std::string fingerprint = campaignFingerprint(e->name, opt, campaign.size);
  if (fingerprint != first.fingerprint) {
    throw ConfigError("merge: the " + e->name + " campaign of '" + first.dir +
                      "' is not the one this build and its files define (fingerprint " +
                      first.fingerprint + " there, " + fingerprint +
                      " here: a scenario file, the config or the trial count changed)");
  }
  const auto at = findRecords(ms);
  checkComplete(at, first);

  CampaignResults r;
  r.outcomes.resize(campaign.size);
  r.kept.resize(campaign.size);
  for (const auto& [i, files] : at) {
    RecordReader rd(readText(files.front()), files.front());
    readHead(rd);
    std::vector<TrackPoint> track;
    std::vector<FlightEvaluator::FeaturePoint> features;
    readBody(rd, &r.outcomes[i], &track, &features, &r.kept[i]);
    // The spec comes from the campaign; the record holds what the flight produced.
    const EvaluationSpec spec =
        campaign.evaluation ? campaign.evaluation(i, r.kept[i]) : campaign.trial(i).mission.eval;
    r.outcomes[i].evaluator =
        FlightEvaluator::restored(spec, std::move(track), std::move(features));
  }
  for (const Manifest& m : ms) {
    r.wall_s += m.wall_s;
    r.jobs = std::max(r.jobs, m.jobs);
  }
  std::cerr << "merge: " << campaign.size << " trials of " << e->name << " from " << ms.size()
            << " shards" << std::endl;
  return campaign.report(r);
}

}  // namespace pcvpc::experiments
