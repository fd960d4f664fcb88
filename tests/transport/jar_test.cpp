// The lcm-spy jar holds a compiled class for every .lcm type.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <set>
#include <string>

namespace {

TEST(LcmTypesJar, HoldsAClassForEveryType) {
  const std::string jar = std::string(PCVPC_BINARY_DIR) + "/lcmtypes/pcvpc_lcmtypes.jar";
  ASSERT_TRUE(std::filesystem::exists(jar)) << jar;
  std::set<std::string> classes;
  FILE* p = popen(("jar tf '" + jar + "'").c_str(), "r");
  ASSERT_NE(p, nullptr);
  char buf[512];
  while (fgets(buf, sizeof buf, p) != nullptr) {
    std::string s(buf);
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
    classes.insert(s);
  }
  ASSERT_EQ(pclose(p), 0);
  int types = 0;
  for (const auto& e :
       std::filesystem::directory_iterator(std::string(PCVPC_SOURCE_DIR) + "/lcmtypes")) {
    if (e.path().extension() != ".lcm") continue;
    std::string type = e.path().stem().string();  // pcvpc_imu_t
    type = type.substr(6);                        // imu_t
    EXPECT_EQ(classes.count("pcvpc/" + type + ".class"), 1u) << type;
    ++types;
  }
  EXPECT_EQ(types, 14);  // 13 channel types and detected_tag_t (inside TAG)
}

}  // namespace
