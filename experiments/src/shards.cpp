#include "pcvpc/experiments/shards.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "pcvpc/experiments/trial_record.hpp"
#include "pcvpc/params/params.hpp"
#include "pcvpc/sim/scenario.hpp"

namespace pcvpc::experiments {

using evaluation::EvaluationSpec;
using evaluation::FlightEvaluator;

namespace {

namespace fs = std::filesystem;
using params::ConfigError;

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
      const TrialRecord h = readTrialRecordHead(readPrefix(f.string(), 256), f.string());
      const auto refuse = [&](const std::string& why) {
        throw ConfigError("merge: '" + f.string() + "': " + why);
      };
      if (h.fingerprint != m.fingerprint) refuse("a trial of another campaign (fingerprint)");
      if (h.index >= m.campaign_trials || !m.shard.holds(h.index)) {
        refuse("trial " + std::to_string(h.index) + " does not belong to shard " +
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
    f << trialRecordBytes(m.fingerprint, mine[k], r.outcomes[k], r.kept[k]);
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
  opt.loadConfig(opt.config_path);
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
    TrialRecord rec = readTrialRecord(readText(files.front()), files.front());
    r.kept[i] = std::move(rec.kept);
    r.outcomes[i] = std::move(rec.outcome);
    // The spec comes from the campaign; the record holds what the flight produced.
    const EvaluationSpec spec =
        campaign.evaluation ? campaign.evaluation(i, r.kept[i]) : campaign.trial(i).mission.eval;
    r.outcomes[i].evaluator =
        FlightEvaluator::restored(spec, std::move(rec.track), std::move(rec.features));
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
