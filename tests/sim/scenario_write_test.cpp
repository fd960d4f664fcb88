// The scenario as flown (sim::flownScenarioYaml, what pcvpc_mission_config --scenario-out writes
// for the sim and the flight report of ./pcvpc fly) must be the flight it was written from, bit for
// bit: randomised valid orbits, written as files the way a user writes them (decimal degrees,
// radii, heights, both directions), loaded, given the command line's overrides, written and loaded
// again.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "pcvpc/params/params.hpp"
#include "pcvpc/sim/scenario.hpp"

namespace pcvpc::sim {
namespace {

/// A decimal number in [lo, hi] with 0..max_decimals decimals, as text.
std::string decimal(std::mt19937_64& rng, double lo, double hi, int max_decimals) {
  const int d = std::uniform_int_distribution<int>(0, max_decimals)(rng);
  const double v = std::uniform_real_distribution<double>(lo, hi)(rng);
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(d);
  o << v;
  return o.str();
}

/// An orbit around a post as a user writes it (orbit_post.yaml's shape, every value drawn).
std::string orbitFile(std::mt19937_64& rng, int i) {
  std::uniform_int_distribution<int> coin(0, 1), turns(1, 3);
  std::ostringstream y;
  y << "name: orbit_" << i << "\n"
    << "seed: " << i + 1 << "\n"
    << "initial:\n  at_path_start: true\n"
    << "landmark:\n  p_w: [" << decimal(rng, -20, 20, 2) << ", " << decimal(rng, -20, 20, 2) << ", "
    << decimal(rng, 1.5, 6, 2) << "]\n"
    << "mission:\n  type: trajectory\n  trajectory: orbit\n"
    << "  orbit_radius_m: " << decimal(rng, 0.5, 20, 3) << "\n"
    << "  orbit_height_m: " << decimal(rng, -1, 4, 2) << "\n"
    << "  orbit_turns: " << turns(rng) << "\n"
    << "  orbit_start_deg: " << decimal(rng, -360, 360, 3) << "\n"
    << "  orbit_direction: " << (coin(rng) ? "clockwise" : "anticlockwise") << "\n"
    << "  speed_mps: " << decimal(rng, 1, 8, 1) << "\n"
    << "  speed_profile: " << (coin(rng) ? "thrust_limited" : "trapezoid") << "\n";
  return y.str();
}

void expectSameFlight(const Scenario& a, const Scenario& b, const std::string& what) {
  EXPECT_EQ(a.name, b.name) << what;
  EXPECT_EQ(a.duration_s, b.duration_s) << what;
  EXPECT_EQ(a.seed, b.seed) << what;
  EXPECT_EQ(a.initial.p_w, b.initial.p_w) << what;
  EXPECT_EQ(a.initial.v_w, b.initial.v_w) << what;
  EXPECT_EQ(a.initial.q_wb.coeffs(), b.initial.q_wb.coeffs()) << what;
  EXPECT_EQ(a.landmark.p_w, b.landmark.p_w) << what;
  EXPECT_EQ(params::toYaml(a.mission), params::toYaml(b.mission)) << what;
}

TEST(ScenarioWrite, RandomOrbitsLoadBackAsWritten) {
  const std::filesystem::path dir =
      std::filesystem::path(PCVPC_BINARY_DIR) / "tests" / "scenario_write";
  std::filesystem::create_directories(dir);
  std::mt19937_64 rng(20261225);
  for (int i = 0; i < 300; ++i) {
    const std::string text = orbitFile(rng, i);
    const std::string source = (dir / "source.yaml").string();
    std::ofstream(source) << text;
    // As ./pcvpc fly passes them: no override, or another speed and pass count and run length.
    const bool overridden = i % 3 == 0;
    const double speed = overridden ? 2.0 + 0.37 * (i % 11) : 0.0;
    const int passes = overridden ? 1 + i % 2 : 0;
    const double duration = i % 5 == 0 ? 7.25 + 0.5 * (i % 7) : 0.0;
    const Scenario flown = withOverrides(loadScenario(source), speed, passes, duration);
    std::string written;
    try {
      written = flownScenarioYaml(source, flown, duration, "# as flown\n", "scenario.yaml");
    } catch (const params::ConfigError& e) {
      ADD_FAILURE() << e.what() << "\n" << text;
      continue;
    }
    const std::string out = (dir / "scenario.yaml").string();
    std::ofstream(out) << written;
    expectSameFlight(loadScenario(out), flown, text);
    if (HasFailure()) break;  // one case shown in full is enough
  }
}

TEST(ScenarioWrite, TheNamedScenariosLoadBackAsWritten) {
  for (const std::string& name : scenarioNames()) {
    const std::string source = scenarioPath(name);
    const Scenario flown = loadScenario(source);
    const std::string text = flownScenarioYaml(source, flown, 0.0, "", name + " as flown");
    expectSameFlight(params::loadParamsFromString<Scenario>(text, name), flown, name);
  }
}

}  // namespace
}  // namespace pcvpc::sim
