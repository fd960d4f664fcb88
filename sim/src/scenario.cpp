#include "pcvpc/sim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include "pcvpc/params/params.hpp"
#include "pcvpc/sim/sensors.hpp"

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

namespace {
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
  r.section("landmark", [&](params::ParamReader& c) { params::readFields(c, landmark); });
  r.read("wind_w", wind_w, -50.0, 50.0);
  r.section("mission", [&](params::ParamReader& c) { params::readFields(c, mission); });
  r.section("bounds", [&](params::ParamReader& c) { params::readFields(c, bounds); });
  r.section("faults", [&](params::ParamReader& c) { faults.load(c); });
  if (initial.at_path_start && mission.type != "trajectory") {
    r.fail("initial.at_path_start", "needs a trajectory mission (mission.type: trajectory)");
  }
  try {
    deriveFromMission();
  } catch (const std::invalid_argument& e) {
    r.fail("mission", e.what());
  }
}

std::unique_ptr<model::Trajectory> Scenario::trajectory() const {
  return model::makeTrajectory(mission, landmark.p_w);
}

void Scenario::deriveFromMission() {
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
