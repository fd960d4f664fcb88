#include "pcvpc/sim/scenario.hpp"

#include <cmath>
#include <stdexcept>

#include "pcvpc/params/params.hpp"

namespace pcvpc::sim {

void InitialState::load(params::ParamReader& r) {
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

void LandmarkPose::load(params::ParamReader& r) {
  r.read("p_w", p_w, -1e4, 1e4);
  r.readQuaternion("q_wl", q_wl);
}

void Mission::load(params::ParamReader& r) {
  r.read("type", type, {"hover", "gate_reach", "quarter_circle", "circle_fixed_heading"});
  r.read("d_star_m", d_star_m, 0.1, 100.0);
  r.read("s_star", s_star, -10.0, 10.0);
  r.read("speed_mps", speed_mps, 0.1, 30.0);
  r.read("passes", passes, 1, 100);
}

std::unique_ptr<model::ArcTrajectory> Mission::trajectory() const {
  if (type == "quarter_circle") {
    return std::make_unique<model::ArcTrajectory>(model::quarterCircleSpec(speed_mps, passes));
  }
  if (type == "circle_fixed_heading") {
    model::ArcSpec spec = model::fixedHeadingCircleSpec(speed_mps);
    spec.passes = passes;
    return std::make_unique<model::ArcTrajectory>(spec);
  }
  return nullptr;
}

void FailureBounds::load(params::ParamReader& r) {
  r.read("min_altitude_m", min_altitude_m, 0.0, 1000.0);
  r.read("max_distance_m", max_distance_m, 0.1, 1e5);
  r.read("max_tilt_deg", max_tilt_deg, 1.0, 180.0);
  r.read("stop_on_failure", stop_on_failure);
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

bool Faults::droppedOut(const std::string& stream, double t) const {
  for (const Dropout& d : dropouts) {
    if (d.stream == stream && d.contains(t)) return true;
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
  r.read("duration_s", duration_s, 0.01, 1e5);
  r.read("seed", seed, 0, std::int64_t{1} << 62);
  r.section("initial", [&](params::ParamReader& c) { initial.load(c); });
  r.section("landmark", [&](params::ParamReader& c) { landmark.load(c); });
  r.read("wind_w", wind_w, -50.0, 50.0);
  r.section("mission", [&](params::ParamReader& c) { mission.load(c); });
  r.section("bounds", [&](params::ParamReader& c) { bounds.load(c); });
  r.section("faults", [&](params::ParamReader& c) { faults.load(c); });
}

std::vector<std::string> builtinScenarioNames() {
  return {"gate_reach_1", "gate_reach_2",   "gate_reach_3",        "gate_reach_4",
          "gate_reach_5", "quarter_circle", "circle_fixed_heading"};
}

Scenario builtinScenario(const std::string& name, double speed_mps, int passes) {
  Scenario s;
  s.name = name;
  s.seed = 1;
  if (name.rfind("gate_reach_", 0) == 0 && name.size() == 12 && name[11] >= '1' &&
      name[11] <= '5') {
    const int i = name[11] - '1';  // 0..4
    const double y[] = {6.0, 3.0, 0.0, -3.0, -6.0};
    const double yaw_deg[] = {-30.0, -15.0, 0.0, 15.0, 30.0};
    s.initial.p_w = Vec3(-2.0, y[i], 3.0);
    s.initial.q_wb = Quat(Eigen::AngleAxisd(yaw_deg[i] * M_PI / 180.0, Vec3::UnitZ()));
    s.duration_s = 20.0;
    s.seed = i + 1;
    s.mission.type = "gate_reach";
    s.mission.d_star_m = 2.0;
    s.mission.s_star = Vec2::Zero();
    return s;
  }
  if (name == "quarter_circle" || name == "circle_fixed_heading") {
    if (!(speed_mps > 0.0) || passes < 1) {
      throw std::invalid_argument("builtinScenario: speed must be > 0 and passes >= 1");
    }
    s.mission.type = name;
    s.mission.speed_mps = speed_mps;
    s.mission.passes = passes;
    const auto traj = s.mission.trajectory();
    const model::TrajectorySample s0 = traj->sample(0.0);
    s.initial.p_w = s0.p_w;
    s.initial.v_w = Vec3::Zero();
    s.initial.q_wb = Quat(Eigen::AngleAxisd(s0.yaw, Vec3::UnitZ()));
    s.duration_s = traj->duration() + 2.0;
    return s;
  }
  throw std::invalid_argument("unknown built-in scenario '" + name + "'");
}

Scenario loadScenario(const std::string& name_or_file, double speed_mps, int passes) {
  const auto ends_with = [&](const std::string& suffix) {
    return name_or_file.size() >= suffix.size() &&
           name_or_file.compare(name_or_file.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  if (name_or_file.find('/') != std::string::npos || ends_with(".yaml") || ends_with(".yml")) {
    Scenario s = params::loadParams<Scenario>(name_or_file);
    return s;
  }
  return builtinScenario(name_or_file, speed_mps, passes);
}

}  // namespace pcvpc::sim
