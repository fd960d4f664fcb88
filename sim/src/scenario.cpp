#include "pcvpc/sim/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "pcvpc/params/params.hpp"
#include "pcvpc/sim/sensors.hpp"
#include "pcvpc/sim/sim_params.hpp"

namespace pcvpc::sim {

void InitialState::load(params::ParamReader& r) {
  r.read("at_path_start", at_path_start);
  if (at_path_start) {
    for (const char* key : {"p_w", "v_w", "yaw_deg", "q_wb", "omega_b"}) {
      if (r.has(key)) r.fail(key, "not with at_path_start: true (the start is derived)");
    }
    return;
  }
  r.read("p_w", p_w, -1e4, 1e4);
  r.read("v_w", v_w, -100.0, 100.0);
  if (r.has("yaw_deg") && r.has("q_wb")) r.fail("yaw_deg", "give either yaw_deg or q_wb, not both");
  if (r.has("yaw_deg")) {
    double yaw_deg = 0.0;
    r.read("yaw_deg", yaw_deg, -360.0, 360.0);
    q_wb = Quat(Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Vec3::UnitZ()));
  }
  r.readQuaternion("q_wb", q_wb);
  r.read("omega_b", omega_b, -50.0, 50.0);
}

void Landmark::load(params::ParamReader& r) {
  if (!r.has("name")) r.fail("name", "required: a name for landmark_order");
  r.read("name", name);
  if (name.empty()) r.fail("name", "must not be empty");
  r.read("p_w", p_w, -1e4, 1e4);
  r.readQuaternion("q_wl", q_wl);
  has_gate = r.has("gate");
  r.section("gate", [&](params::ParamReader& g) {
    for (const char* key : {"inner_m", "outer_m"}) {
      if (!g.has(key)) g.fail(key, "required (edges of the opening and of the frame)");
    }
    g.read("inner_m", gate.inner_m, 0.01, 100.0);
    g.read("outer_m", gate.outer_m, 0.01, 100.0);
    if (!(gate.outer_m > gate.inner_m)) {
      std::ostringstream os;
      os << "value " << gate.outer_m << " must be larger than inner_m (" << gate.inner_m << ")";
      g.fail("outer_m", os.str());
    }
  });
  if (!r.has("tags")) r.fail("tags", "required: 1..64 tags [{id, size_m, p_l, q_lt}]");
  r.sequence("tags", [&](std::size_t, params::ParamReader& t) {
    TagSpec tag;
    for (const char* key : {"id", "size_m"}) {
      if (!t.has(key)) t.fail(key, "required");
    }
    t.read("id", tag.id, 0, 1000000);
    t.read("size_m", tag.size_m, 0.01, 100.0);
    t.read("p_l", tag.p_l, -100.0, 100.0);
    t.readQuaternion("q_lt", tag.q_lt);
    tags.push_back(tag);
  });
  if (tags.empty() || tags.size() > 64) r.fail("tags", "expected 1..64 tags");
  r.read("bundle", bundle);
  if (bundle && tags.size() < 2) r.fail("bundle", "a bundle needs at least 2 tags");
}

LandmarkPose Landmark::tagPose(std::size_t i) const {
  const TagSpec& t = tags.at(i);
  LandmarkPose pose;
  pose.p_w = p_w + q_wl * t.p_l;
  pose.q_wl = (q_wl * t.q_lt).normalized();
  return pose;
}

std::vector<int> Landmark::tagIds() const {
  std::vector<int> ids;
  for (const TagSpec& t : tags) ids.push_back(t.id);
  return ids;
}

std::vector<double> Landmark::tagPosesL() const {
  std::vector<double> poses;
  for (const TagSpec& t : tags) {
    const Quat q = t.q_lt.normalized();
    poses.insert(poses.end(), {t.p_l.x(), t.p_l.y(), t.p_l.z(), q.w(), q.x(), q.y(), q.z()});
  }
  return poses;
}

namespace {
/// The `landmarks:` list (names and tag ids unique) and its default order.
void readLandmarks(params::ParamReader& r, std::vector<Landmark>* out,
                   std::vector<std::string>* order) {
  std::vector<Landmark>& landmarks = *out;
  if (!r.has("landmarks")) return;
  r.sequence("landmarks", [&](std::size_t, params::ParamReader& c) {
    Landmark l;
    l.load(c);
    for (const Landmark& other : landmarks) {
      if (other.name == l.name) c.fail("name", "'" + l.name + "' names two landmarks");
    }
    for (std::size_t k = 0; k < l.tags.size(); ++k) {
      const int id = l.tags[k].id;
      bool twice = false;
      for (std::size_t j = 0; j < k; ++j) twice = twice || l.tags[j].id == id;
      for (const Landmark& other : landmarks) {
        for (const TagSpec& t : other.tags) twice = twice || t.id == id;
      }
      if (twice) {
        c.fail("tags[" + std::to_string(k) + "].id",
               "tag id " + std::to_string(id) + " used twice (ids are unique in a scenario)");
      }
    }
    landmarks.push_back(l);
  });
  if (landmarks.empty() || landmarks.size() > 64) r.fail("landmarks", "expected 1..64 landmarks");
  for (const Landmark& l : landmarks) order->push_back(l.name);  // default order
}

/// The per-node sections as text: each a mapping, the sim's loading as the sim's own file would
/// over the built-in defaults with the vehicle's keys, the controller's without a mission, none
/// setting a node key that `vehicle` sets.
void readNodeSections(params::ParamReader& r, const VehicleSpec& vehicle,
                      std::map<std::string, std::string>* out) {
  const std::string& file = r.sourceName();
  const std::vector<VehicleSpec::Assignment> set_by_vehicle = vehicle.assignments();
  for (const std::string& node : Scenario::nodeSections()) {
    if (!r.has(node)) continue;
    const std::string text = r.yamlText(node);
    if (text.empty()) continue;
    params::ParamReader::fromString(text, file, node);  // a mapping, or it names the key
    if (node == "sim") {
      SimParams base;
      try {
        base = params::overlayParamsFromString(SimParams(), vehicle.nodeYaml("sim"), file, "sim");
      } catch (const params::ConfigError&) {
        base = SimParams();  // the vehicle's own problem: runner::stackFor names its key
      }
      params::overlayParamsFromString(base, text, file, node);
    }
    for (const std::string& leaf : params::leafKeys(text, file)) {
      const std::string key = node + "." + leaf;
      if (node == "controller" && params::keysOverlap(leaf, "mission")) {
        throw params::ConfigError(file, key,
                                  "the controller's mission is the scenario's own (its mission: "
                                  "section, relative to the landmark), not a node key");
      }
      for (const VehicleSpec::Assignment& a : set_by_vehicle) {
        if (params::keysOverlap(key, a.node_key)) {
          throw params::ConfigError(file, key,
                                    "also set by 'vehicle." + a.vehicle_key +
                                        "' (a vehicle key sets " + a.node_key +
                                        " for every node that reads it): give it once");
        }
      }
    }
    (*out)[node] = text;
  }
}

void readWindow(params::ParamReader& c, TimeWindow* w) {
  c.read("t0_s", w->t0_s, 0.0, 1e6);
  c.read("t1_s", w->t1_s, 0.0, 1e6);
  if (w->t1_s < w->t0_s) c.fail("t1_s", "must not be before t0_s");
}
}  // namespace

void Faults::load(params::ParamReader& r) {
  r.read("frame_drop_probability", frame_drop_probability, 0.0, 1.0);
  r.sequence("frame_drops", [&](std::size_t, params::ParamReader& c) {
    FrameDrops f;
    readWindow(c, &f);
    c.read("probability", f.probability, 0.0, 1.0);
    std::int64_t seed = 1;
    c.read("seed", seed, std::int64_t{0}, std::int64_t{1} << 62);
    f.seed = static_cast<std::uint64_t>(seed);
    frame_drops.push_back(f);
  });
  r.sequence("occlusions", [&](std::size_t, params::ParamReader& c) {
    Occlusion o;
    readWindow(c, &o);
    c.read("mode", o.mode, {"tag", "blank"});
    occlusions.push_back(o);
  });
  r.sequence("dropouts", [&](std::size_t, params::ParamReader& c) {
    Dropout d;
    readWindow(c, &d);
    c.read("stream", d.stream, {"imu", "velocity", "heading", "camera"});
    dropouts.push_back(d);
  });
}

bool FrameDrops::drops(double t) const {
  if (!contains(t)) return false;
  // A uniform number in [0, 1) from the exposure time on the microsecond grid and the seed.
  const auto t_us = static_cast<std::uint64_t>(std::llround(t * 1e6));
  const double u = static_cast<double>(streamSeed(seed, t_us) >> 11) * 0x1.0p-53;
  return u < probability;
}

bool Faults::droppedOut(const std::string& stream, double t) const {
  for (const Dropout& d : dropouts) {
    if (d.stream == stream && d.contains(t)) return true;
  }
  if (stream == "camera") {
    for (const FrameDrops& f : frame_drops) {
      if (f.drops(t)) return true;
    }
  }
  return false;
}

const Occlusion* Faults::occlusionAt(double t) const {
  for (const Occlusion& o : occlusions) {
    if (o.contains(t)) return &o;
  }
  return nullptr;
}

void Scenario::load(params::ParamReader& r) {
  r.read("name", name);
  duration_from_mission = !r.has("duration_s");
  r.read("duration_s", duration_s, 0.01, 1e5);
  r.read("seed", seed, 0, std::int64_t{1} << 62);
  r.section("initial", [&](params::ParamReader& c) { initial.load(c); });
  if (r.has("landmark") && r.has("landmarks")) {
    r.fail("landmarks", "give either landmark (one tag) or landmarks (a list), not both");
  }
  r.section("landmark", [&](params::ParamReader& c) { params::readFields(c, landmark); });
  readLandmarks(r, &landmarks, &landmark_order);
  r.read("wind_w", wind_w, -50.0, 50.0);
  r.section("mission", [&](params::ParamReader& c) {
    if (landmarks.empty()) {
      if (c.has("landmark_order")) c.fail("landmark_order", "needs a landmarks: list");
    } else {
      std::vector<std::string> names;
      for (const Landmark& l : landmarks) names.push_back(l.name);
      c.read("landmark_order", landmark_order, names, 1, 1000);
    }
    params::readFields(c, mission);
  });
  r.section("bounds", [&](params::ParamReader& c) { params::readFields(c, bounds); });
  r.section("faults", [&](params::ParamReader& c) { faults.load(c); });
  source = r.sourceName();
  r.section("vehicle", [&](params::ParamReader& c) { vehicle.load(c); });
  readNodeSections(r, vehicle, &node_params);
  if (initial.at_path_start && mission.type != "trajectory") {
    r.fail("initial.at_path_start", "needs a trajectory mission (mission.type: trajectory)");
  }
  try {
    deriveFromMission();
  } catch (const std::invalid_argument& e) {
    r.fail("mission", e.what());
  }
}

const std::vector<std::string>& Scenario::nodeSections() {
  static const std::vector<std::string> kNodes = {"sim", "perception", "estimator", "controller"};
  return kNodes;
}

const Landmark* Scenario::findLandmark(const std::string& landmark_name) const {
  for (const Landmark& l : landmarks) {
    if (l.name == landmark_name) return &l;
  }
  return nullptr;
}

std::vector<std::pair<int, double>> Scenario::tagList() const {
  std::vector<std::pair<int, double>> out;
  if (landmarks.empty()) return out;
  const Landmark* first = landmark_order.empty() ? nullptr : findLandmark(landmark_order.front());
  if (first == nullptr) throw std::invalid_argument("landmark_order does not name a landmark");
  const TagSpec& target = first->tags.front();
  out.emplace_back(target.id, target.size_m);
  for (const Landmark& l : landmarks) {
    for (const TagSpec& t : l.tags) {
      if (t.id != target.id) out.emplace_back(t.id, t.size_m);
    }
  }
  return out;
}

std::unique_ptr<model::Trajectory> Scenario::trajectory() const {
  return model::makeTrajectory(mission, landmark.p_w);
}

void Scenario::deriveFromMission() {
  if (!landmarks.empty()) {
    const Landmark* target =
        landmark_order.empty() ? nullptr : findLandmark(landmark_order.front());
    if (target == nullptr) throw std::invalid_argument("landmark_order does not name a landmark");
    if (target->isBundle()) {
      landmark.p_w = target->p_w;
      landmark.q_wl = target->q_wl;
    } else {
      landmark = target->tagPose(0);
    }
  }
  if (mission.type == "trajectory" && mission.trajectory == "gates") deriveCourse();
  const auto traj = trajectory();  // throws std::invalid_argument for an unusable path
  if (traj == nullptr) {
    if (initial.at_path_start) {
      throw std::invalid_argument("initial.at_path_start needs a trajectory mission");
    }
    return;
  }
  if (initial.at_path_start) {
    const model::TrajectorySample s0 = traj->sample(0.0);
    initial.p_w = s0.p_w;
    initial.v_w = Vec3::Zero();
    initial.q_wb = Quat(Eigen::AngleAxisd(s0.yaw, Vec3::UnitZ()));
    initial.omega_b = Vec3::Zero();
  }
  if (duration_from_mission) duration_s = kArmingS + traj->duration() + kSettleS;
}

void Scenario::deriveCourse() {
  if (landmarks.empty()) {
    if (model::courseGates(mission).empty()) {
      throw std::invalid_argument("trajectory: gates needs a `landmarks:` list with gates");
    }
    return;  // a course given in the mission itself
  }
  if (initial.at_path_start) {
    throw std::invalid_argument("trajectory: gates starts at initial.p_w (no at_path_start)");
  }
  mission.course_start_l = initial.p_w - landmark.p_w;
  mission.course_gates_l.clear();
  mission.course_tags_l.clear();
  mission.course_tag_ids.clear();
  for (const std::string& name : landmark_order) {
    const Landmark* l = findLandmark(name);
    if (l == nullptr || !l->has_gate || l->tags.empty()) {
      throw std::invalid_argument("trajectory: gates: landmark '" + name +
                                  "' of landmark_order has no gate or no tag");
    }
    const LandmarkPose tag = l->tagPose(0);
    const Vec3 gp = l->p_w - landmark.p_w;
    const Vec3 tp = tag.p_w - landmark.p_w;
    const Quat ql = l->q_wl.normalized(), qt = tag.q_wl.normalized();
    for (double v : {gp.x(), gp.y(), gp.z(), ql.w(), ql.x(), ql.y(), ql.z()}) {
      mission.course_gates_l.push_back(v);
    }
    for (double v : {tp.x(), tp.y(), tp.z(), qt.w(), qt.x(), qt.y(), qt.z()}) {
      mission.course_tags_l.push_back(v);
    }
    mission.course_tag_ids.push_back(l->tags.front().id);
  }
}

Scenario Scenario::atSpeed(double speed_mps, int passes) const {
  if (mission.type != "trajectory") {
    throw std::invalid_argument("scenario '" + name + "' is not a trajectory mission");
  }
  Scenario s = *this;
  s.mission.speed_mps = speed_mps;
  s.mission.passes = passes;
  params::validate(s.mission, "scenario '" + name + "' mission");
  s.deriveFromMission();
  return s;
}

Scenario withOverrides(const Scenario& scenario, double speed_mps, int passes, double duration_s) {
  Scenario s = scenario;
  if (speed_mps > 0.0 || passes > 0) {
    if (s.mission.type != "trajectory") {
      throw params::ConfigError(std::string(speed_mps > 0.0 ? "--speed" : "--passes") +
                                ": scenario '" + s.name + "' is a " + s.mission.type +
                                " mission, not a trajectory");
    }
    s = s.atSpeed(speed_mps > 0.0 ? speed_mps : s.mission.speed_mps,
                  passes > 0 ? passes : s.mission.passes);
  }
  if (duration_s > 0.0) {
    s.duration_s = duration_s;
    s.duration_from_mission = false;
  }
  return s;
}

std::string flownScenarioYaml(const std::string& source_path, const Scenario& flown,
                              double duration_s, const std::string& header,
                              const std::string& written_name) {
  YAML::Node s;
  try {
    s = YAML::LoadFile(source_path);
  } catch (const YAML::Exception& e) {
    throw params::ConfigError(source_path + ": " + e.what());
  }
  s["name"] = flown.name;
  s["mission"] = YAML::Load(params::toYaml(flown.mission));
  if (duration_s > 0.0) s["duration_s"] = duration_s;
  // The vehicle and the node sections flown, which code may have set (an experiment's vehicle).
  if (flown.vehicle.empty()) {
    s.remove("vehicle");
  } else {
    s["vehicle"] = YAML::Load(params::toYaml(flown.vehicle));
  }
  for (const std::string& node : Scenario::nodeSections()) {
    const auto it = flown.node_params.find(node);
    if (it == flown.node_params.end()) {
      s.remove(node);
    } else {
      s[node] = YAML::Load(it->second);
    }
  }
  const std::string text = header + YAML::Dump(s) + "\n";

  // The file must be the flight: every quantity the sim and the evaluation take from it, bit for
  // bit (a start an ulp away is another flight, and its replay differs).
  Scenario back;
  {
    params::ParamReader r = params::ParamReader::fromString(text, written_name);
    back.load(r);
    r.finish();
  }
  const auto same_q = [](const Quat& a, const Quat& b) { return a.coeffs() == b.coeffs(); };
  const std::pair<const char*, bool> same[] = {
      {"name", back.name == flown.name},
      {"duration_s", back.duration_s == flown.duration_s},
      {"seed", back.seed == flown.seed},
      {"initial.p_w", back.initial.p_w == flown.initial.p_w},
      {"initial.v_w", back.initial.v_w == flown.initial.v_w},
      {"initial.q_wb", same_q(back.initial.q_wb, flown.initial.q_wb)},
      {"landmark.p_w", back.landmark.p_w == flown.landmark.p_w},
      {"landmark.q_wl", same_q(back.landmark.q_wl, flown.landmark.q_wl)},
      {"mission", params::toYaml(back.mission) == params::toYaml(flown.mission)},
      {"vehicle", params::toYaml(back.vehicle) == params::toYaml(flown.vehicle)},
      {"node sections", back.node_params == flown.node_params}};
  for (const auto& [what, ok] : same) {
    if (!ok) {
      throw params::ConfigError(written_name + ": written scenario does not load back the same (" +
                                what + ")");
    }
  }
  return text;
}

std::string scenarioDirectory() {
  const char* env = std::getenv("PCVPC_SCENARIO_DIR");
  if (env != nullptr && *env != '\0') return env;
  return PCVPC_SCENARIO_DIR;
}

std::vector<std::string> scenarioNames() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(scenarioDirectory(), ec)) {
    if (e.is_regular_file() && e.path().extension() == ".yaml") {
      names.push_back(e.path().stem().string());
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::string scenarioPath(const std::string& name_or_file) {
  const auto ends_with = [&](const std::string& suffix) {
    return name_or_file.size() >= suffix.size() &&
           name_or_file.compare(name_or_file.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  std::string path = name_or_file;
  if (name_or_file.find('/') == std::string::npos && !ends_with(".yaml") && !ends_with(".yml")) {
    path = scenarioDirectory() + "/" + name_or_file + ".yaml";
    if (!std::filesystem::is_regular_file(path)) {
      std::string known;
      for (const std::string& n : scenarioNames()) known += (known.empty() ? "" : ", ") + n;
      throw params::ConfigError("scenario '" + name_or_file + "': unknown (known: " + known +
                                "; or give a YAML file)");
    }
  }
  return path;
}

Scenario loadScenario(const std::string& name_or_file) {
  const std::string path = scenarioPath(name_or_file);
  params::ParamReader r = params::ParamReader::fromFile(path);
  const bool named = r.has("name");
  Scenario s;
  s.load(r);
  r.finish();
  if (!named) s.name = std::filesystem::path(path).stem().string();
  return s;
}

}  // namespace pcvpc::sim
