// Config errors: every kind of bad value exits with code 2 and one line naming file, key, range.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "pcvpc/params/params.hpp"

namespace {

struct Result {
  int rc;
  std::string out;
};

Result probe(const std::string& yaml, const std::string& name) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << yaml;
  const std::string cmd = std::string(PCVPC_BINARY_DIR) + "/tests/params_probe '" + path + "' 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[512];
  while (fgets(buf, sizeof buf, p) != nullptr) out += buf;
  const int st = pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

void expectError(const std::string& yaml, const std::string& name,
                 const std::vector<std::string>& parts) {
  const Result r = probe(yaml, name);
  EXPECT_EQ(r.rc, 2) << r.out;
  EXPECT_NE(r.out.find(name), std::string::npos) << "message must name the file: " << r.out;
  for (const auto& s : parts)
    EXPECT_NE(r.out.find(s), std::string::npos) << "missing '" << s << "' in: " << r.out;
  // One line.
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
}

TEST(ParamsConfig, DefaultsWithoutAFile) {
  const std::string cmd = std::string(PCVPC_BINARY_DIR) + "/tests/params_probe 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  char buf[256] = {0};
  ASSERT_NE(fgets(buf, sizeof buf, p), nullptr);
  EXPECT_EQ(pclose(p), 0);
  EXPECT_NE(std::string(buf).find("ok mass_kg=1.5 rate_hz=200 tau_up_s=0.0125"), std::string::npos)
      << buf;
}

TEST(ParamsConfig, ValidFileIsApplied) {
  const Result r = probe("mass_kg: 2.0\nmotor:\n  tau_up_s: 0.02\nyaw_deg: 90\n", "good.yaml");
  EXPECT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("mass_kg=2 rate_hz=200 tau_up_s=0.02 yaw_rad=1.5708"), std::string::npos)
      << r.out;
}

TEST(ParamsConfig, UnknownKeyExits2) {
  expectError("mass_kg: 2\nmas_kg: 3\n", "unknown.yaml", {"'mas_kg'", "unknown key"});
}
TEST(ParamsConfig, UnknownNestedKeyNamesTheDottedPath) {
  expectError("motor:\n  tau_dn_s: 0.1\n", "nested.yaml", {"'motor.tau_dn_s'", "unknown key"});
}
TEST(ParamsConfig, WrongTypeExits2) {
  expectError("mass_kg: heavy\n", "type.yaml", {"'mass_kg'", "[0.1, 20]"});
}
TEST(ParamsConfig, OutOfRangeExits2) {
  expectError("mass_kg: 50\n", "range.yaml", {"'mass_kg'", "out of range", "[0.1, 20]"});
}
TEST(ParamsConfig, NestedOutOfRangeExits2) {
  expectError("motor:\n  tau_up_s: 5\n", "nrange.yaml", {"'motor.tau_up_s'", "[0.0001, 1]"});
}
TEST(ParamsConfig, NonFiniteExits2) {
  expectError("mass_kg: .nan\n", "nan.yaml", {"'mass_kg'", "not finite"});
}
TEST(ParamsConfig, InfiniteExits2) {
  expectError("mass_kg: .inf\n", "inf.yaml", {"'mass_kg'", "not finite"});
}
TEST(ParamsConfig, IntegerGivenAFractionExits2) {
  expectError("rate_hz: 2.5\n", "int.yaml", {"'rate_hz'", "[1, 10000]"});
}
TEST(ParamsConfig, BadBoolExits2) {
  expectError("enabled: maybe\n", "bool.yaml", {"'enabled'", "true or false"});
}
TEST(ParamsConfig, StringNotInAllowedSetExits2) {
  expectError("mode: bfgs\n", "enum.yaml", {"'mode'", "{slsqp, ccsaq}"});
}
TEST(ParamsConfig, VectorOfWrongLengthExits2) {
  expectError("p_cb_b: [0.1, 0]\n", "len.yaml", {"'p_cb_b'", "3"});
}
TEST(ParamsConfig, VectorElementOutOfRangeNamesTheIndex) {
  expectError("p_cb_b: [0.1, 0, 3]\n", "elem.yaml", {"'p_cb_b[2]'", "[-1, 1]"});
}
TEST(ParamsConfig, NonUnitQuaternionExits2) {
  expectError("q_bc: [1, 1, 0, 0]\n", "quat.yaml", {"'q_bc'", "unit norm"});
}
TEST(ParamsConfig, AngleInDegreesOutOfRange) {
  expectError("yaw_deg: 270\n", "deg.yaml", {"'yaw_deg'", "[-180, 180]"});
}
TEST(ParamsConfig, MalformedYamlNamesLineAndColumn) {
  expectError("mass_kg: [1, 2\n", "syntax.yaml", {"line", "column"});
}
TEST(ParamsConfig, MissingFileExits2) {
  const std::string cmd =
      std::string(PCVPC_BINARY_DIR) + "/tests/params_probe /nonexistent/x.yaml 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  char buf[256] = {0};
  ASSERT_NE(fgets(buf, sizeof buf, p), nullptr);
  const int st = pclose(p);
  EXPECT_EQ(WEXITSTATUS(st), 2);
  EXPECT_NE(std::string(buf).find("/nonexistent/x.yaml: cannot open file"), std::string::npos)
      << buf;
}

TEST(ParamsReader, InProcessErrorsAreConfigErrors) {
  struct P {
    double x = 1;
    void load(pcvpc::params::ParamReader& r) { r.read("x", x, 0, 2); }
  };
  EXPECT_THROW(pcvpc::params::loadParamsFromString<P>("x: 3\n"), pcvpc::params::ConfigError);
  EXPECT_DOUBLE_EQ(pcvpc::params::loadParamsFromString<P>("x: 0.5\n").x, 0.5);
  EXPECT_DOUBLE_EQ(pcvpc::params::loadParamsFromString<P>("{}\n").x, 1.0);
}

TEST(ParamsReader, IntegerListNamesTheBadElement) {
  struct P {
    std::vector<int> v{7};
    void load(pcvpc::params::ParamReader& r) { r.read("v", v, 1, 10, 0, 3); }
  };
  using pcvpc::params::loadParamsFromString;
  EXPECT_EQ(loadParamsFromString<P>("v: [1, 2, 10]\n").v, (std::vector<int>{1, 2, 10}));
  EXPECT_TRUE(loadParamsFromString<P>("v: []\n").v.empty());
  EXPECT_EQ(loadParamsFromString<P>("{}\n").v, (std::vector<int>{7}));
  auto message = [](const std::string& yaml) {
    try {
      loadParamsFromString<P>(yaml, "list.yaml");
    } catch (const pcvpc::params::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const std::string fraction = message("v: [1, 2.5]\n");
  EXPECT_NE(fraction.find("'v[1]'"), std::string::npos) << fraction;
  EXPECT_NE(fraction.find("expected an integer in [1, 10]"), std::string::npos) << fraction;
  const std::string range = message("v: [0]\n");
  EXPECT_NE(range.find("'v[0]'"), std::string::npos) << range;
  EXPECT_NE(range.find("out of range [1, 10]"), std::string::npos) << range;
  EXPECT_NE(message("v: [1, 2, 3, 4]\n").find("got 4 elements"), std::string::npos);
  EXPECT_NE(message("v: 3\n").find("expected a list"), std::string::npos);
}

}  // namespace
