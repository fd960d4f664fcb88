// Layers of params (runner::stackFor stacks them: defaults < scenario < --config < flags): a file
// loaded over a struct that already holds values changes only the keys it holds, runs the
// struct's checks on the result and names its own file; optional keys are set only where a file
// holds them and written only when set; the dotted keys a file sets are what it holds.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "pcvpc/params/params.hpp"

namespace {

using pcvpc::params::ConfigError;
using pcvpc::params::DerivedFlag;

struct Inner {
  double tau_s = 0.5;
  std::vector<double> gains{1.0, 2.0};
  template <class V>
  void visit(V& v) {
    v.field("tau_s", tau_s, 0.1, 1.0, "time constant [s]");
    v.field("gains", gains, 0.0, 10.0, "gains [-]");
  }
};

struct Layered {
  double lo = 1.0;
  double hi = 2.0;
  int n = 3;
  Eigen::Quaterniond q{1.0, 0.0, 0.0, 0.0};
  double yaw_rad = 0.0;
  DerivedFlag fancy;
  std::string mode = "a";
  Inner inner;
  template <class V>
  void visit(V& v) {
    v.field("lo", lo, 0.0, 10.0, "lower [-]");
    v.field("hi", hi, 0.0, 10.0, "upper [-]");
    v.check("hi", hi > lo, "must exceed lo");
    v.field("n", n, 1, 5, "count [-]");
    v.quaternion("q", q, "rotation");
    v.degrees("yaw_deg", yaw_rad, -180.0, 180.0, "heading [deg]");
    v.flag("fancy", fancy, "a fancy switch", "on when mode is b");
    v.choice("mode", mode, {"a", "b"}, "mode");
    v.derive(fancy, mode == "b");
    v.section("inner", inner, "nested");
  }
};

/// A base that differs from the built-in defaults in every key (what a first layer leaves).
Layered base() {
  Layered b;
  b.lo = 3.0;
  b.hi = 4.0;
  b.n = 5;
  b.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  b.yaw_rad = 0.25;
  b.mode = "b";
  b.inner.tau_s = 0.9;
  b.inner.gains = {7.0};
  return b;
}

TEST(ParamsOverlay, OnlyTheKeysAFileHoldsChangeTheStructBelow) {
  using pcvpc::params::overlayParamsFromString;
  using pcvpc::params::toYaml;
  const Layered b = base();
  const Layered o = overlayParamsFromString(b, "n: 2\ninner: {tau_s: 0.2}\n", "layer.yaml");
  EXPECT_EQ(o.n, 2);
  EXPECT_EQ(o.inner.tau_s, 0.2);
  // Every other key, in the section too, is the base's, not the built-in default.
  EXPECT_EQ(o.lo, 3.0);
  EXPECT_EQ(o.hi, 4.0);
  EXPECT_EQ(o.q.coeffs(), b.q.coeffs());
  EXPECT_EQ(o.yaw_rad, 0.25);
  EXPECT_EQ(o.mode, "b");
  EXPECT_EQ(o.inner.gains, std::vector<double>{7.0});
  // An empty layer is the base, key for key.
  EXPECT_EQ(toYaml(overlayParamsFromString(b, "", "empty.yaml")), toYaml(b));
  // A list is a value: the layer's replaces the base's whole.
  EXPECT_EQ(overlayParamsFromString(b, "inner: {gains: [1, 2, 3]}\n", "l.yaml").inner.gains,
            (std::vector<double>{1.0, 2.0, 3.0}));
  // A switch the base left to its rule stays so (and follows the rule on the result); one the
  // layer sets is set.
  EXPECT_FALSE(o.fancy.isSet());
  EXPECT_TRUE(o.fancy);  // mode b: the rule's value
  const Layered a = overlayParamsFromString(b, "mode: a\n", "l.yaml");
  EXPECT_FALSE(a.fancy);
  EXPECT_FALSE(a.fancy.isSet());
  const Layered set = overlayParamsFromString(b, "fancy: false\n", "l.yaml");
  EXPECT_TRUE(set.fancy.isSet());
  EXPECT_FALSE(set.fancy);
  // A switch a lower layer set survives a layer that does not hold it.
  EXPECT_TRUE(overlayParamsFromString(set, "n: 1\n", "l2.yaml").fancy.isSet());
  EXPECT_FALSE(overlayParamsFromString(set, "n: 1\n", "l2.yaml").fancy);
}

TEST(ParamsOverlay, ChecksRunOnTheResultAndErrorsNameTheLayersFileAndKey) {
  using pcvpc::params::overlayParamsFromString;
  // hi 2.5 is above the default lo (1) but below the base's (3): the check sees the result.
  try {
    overlayParamsFromString(base(), "hi: 2.5\n", "layer.yaml");
    ADD_FAILURE() << "hi below the base's lo was accepted";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "layer.yaml: key 'hi': must exceed lo");
    EXPECT_EQ(e.key(), "hi");
    EXPECT_EQ(e.problem(), "must exceed lo");
  }
  EXPECT_NO_THROW(overlayParamsFromString(Layered(), "hi: 2.5\n", "layer.yaml"));
  // The range is the field's, and a prefix names where the text sits in its file.
  try {
    overlayParamsFromString(base(), "inner: {tau_s: 7}\n", "scenario.yaml", "controller");
    ADD_FAILURE() << "an out-of-range key was accepted";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "scenario.yaml: key 'controller.inner.tau_s': value 7 out of range [0.1, 1]");
  }
  EXPECT_THROW(overlayParamsFromString(base(), "nope: 1\n", "layer.yaml"), ConfigError);
  EXPECT_THROW(overlayParamsFromString(base(), "[1, 2]\n", "layer.yaml"), ConfigError);
}

struct Optionals {
  std::optional<double> mass_kg;
  std::optional<int> width_px;
  std::optional<Eigen::Vector3d> p_m;
  std::optional<std::array<double, 3>> k;
  std::optional<Eigen::Quaterniond> q;
  std::optional<double> tilt_rad;
  template <class V>
  void visit(V& v) {
    v.field("mass_kg", mass_kg, 0.01, 100.0, "mass [kg]");
    v.field("width_px", width_px, 1, 100, "width [px]");
    v.field("p_m", p_m, -1.0, 1.0, "offset [m]");
    v.field("k", k, -1.0, 1.0, "coefficients [-]");
    v.quaternion("q", q, "rotation");
    v.degrees("tilt_deg", tilt_rad, -90.0, 90.0, "tilt [deg]");
    v.check("tilt_deg", !(q && tilt_rad), "give either q or tilt_deg");
  }
};

struct HoldsOptionals {
  Optionals opt;
  double x = 1.0;
  template <class V>
  void visit(V& v) {
    v.section("opt", opt, "optional keys");
    v.field("x", x, 0.0, 2.0, "x [-]");
  }
};

TEST(ParamsOptional, AnOptionalKeyIsSetOnlyWhereAFileHoldsItAndWrittenOnlyWhenSet) {
  using pcvpc::params::loadParamsFromString;
  using pcvpc::params::toYaml;
  const Optionals none = loadParamsFromString<Optionals>("");
  EXPECT_FALSE(none.mass_kg || none.width_px || none.p_m || none.k || none.q || none.tilt_rad);
  EXPECT_EQ(toYaml(none), "");
  // A section with no key set is left out of the text.
  EXPECT_EQ(toYaml(HoldsOptionals()).find("opt:"), std::string::npos) << toYaml(HoldsOptionals());

  const Optionals some = loadParamsFromString<Optionals>(
      "mass_kg: 2.5\np_m: [0.1, 0, -0.2]\nk: [0.5, 0, 0]\ntilt_deg: 20\n", "o.yaml");
  ASSERT_TRUE(some.mass_kg && some.p_m && some.k && some.tilt_rad);
  EXPECT_FALSE(some.width_px || some.q);
  EXPECT_EQ(*some.mass_kg, 2.5);
  EXPECT_EQ(*some.p_m, Eigen::Vector3d(0.1, 0.0, -0.2));
  EXPECT_EQ(*some.tilt_rad, 20.0 * M_PI / 180.0);
  // Written: only the keys set, and they load back bit for bit.
  const std::string text = toYaml(some);
  EXPECT_EQ(text.find("width_px"), std::string::npos) << text;
  EXPECT_EQ(text.find("q:"), std::string::npos) << text;
  const Optionals back = loadParamsFromString<Optionals>(text, "written.yaml");
  EXPECT_EQ(toYaml(back), text);
  EXPECT_EQ(*back.tilt_rad, *some.tilt_rad);
  EXPECT_EQ(*back.p_m, *some.p_m);

  // A given key is held to its range, named with its dotted key; checks see what is set.
  try {
    loadParamsFromString<HoldsOptionals>("opt: {mass_kg: 500}\n", "o.yaml");
    ADD_FAILURE() << "an out-of-range optional key was accepted";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "o.yaml: key 'opt.mass_kg': value 500 out of range [0.01, 100]");
  }
  EXPECT_THROW(loadParamsFromString<Optionals>("q: [1, 0, 0, 0]\ntilt_deg: 5\n"), ConfigError);
  EXPECT_THROW(loadParamsFromString<Optionals>("q: [2, 0, 0, 0]\n"), ConfigError);
  // Validation of a struct built in code checks what is set, and only that.
  Optionals code;
  EXPECT_NO_THROW(pcvpc::params::validate(code, "code"));
  code.width_px = 0;
  EXPECT_THROW(pcvpc::params::validate(code, "code"), ConfigError);
}

TEST(ParamsKeys, TheKeysAFileSetsAreItsValuesThatAreNotMappings) {
  using pcvpc::params::keysOverlap;
  using pcvpc::params::leafKeys;
  using pcvpc::params::valueAt;
  EXPECT_EQ(leafKeys("camera_mount: {q_bc: [1, 0, 0, 0]}\nocp: {weights: {q_p: [1, 2]}}\nn: 3\n",
                     "f.yaml"),
            (std::vector<std::string>{"camera_mount.q_bc", "ocp.weights.q_p", "n"}));
  EXPECT_TRUE(leafKeys("", "f.yaml").empty());
  EXPECT_THROW(leafKeys("[1, 2]", "f.yaml"), ConfigError);
  EXPECT_EQ(valueAt("a: {b: [1, 2.5]}\n", "a.b"), std::optional<std::string>("[1, 2.5]"));
  EXPECT_EQ(valueAt("a: {b: 3}\n", "a.c"), std::nullopt);
  EXPECT_EQ(valueAt("a: 3\n", "a.b"), std::nullopt);
  EXPECT_TRUE(keysOverlap("camera_mount", "camera_mount.q_bc"));
  EXPECT_TRUE(keysOverlap("camera_mount.q_bc", "camera_mount.q_bc"));
  EXPECT_FALSE(keysOverlap("camera", "camera_mount.q_bc"));
  EXPECT_FALSE(keysOverlap("camera_mount.q_bc", "camera_mount.p_cb_b"));
  // A number passed on as text arrives bit for bit.
  for (const double v : {0.1, 1.0 / 3.0, 0.5792279653395692, 1e-7, 16.0, -2.5e6}) {
    EXPECT_EQ(std::stod(pcvpc::params::numberText(v)), v) << v;
  }
}

}  // namespace
