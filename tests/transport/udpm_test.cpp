// Two processes exchange every LCM type over udpm:// inside a private network namespace that the
// test creates itself (unshare -n; lo up with multicast and the 224.0.0.0/4 route), so no packet
// can leave the machine. Needs root (CI runs as root); fails, never skips, without it.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

std::string run(const std::string& cmd, int* rc) {
  std::string out;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (p == nullptr) {
    *rc = -1;
    return out;
  }
  char buf[512];
  while (fgets(buf, sizeof buf, p) != nullptr) out += buf;
  const int status = pclose(p);
  *rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

TEST(LcmUdpm, EveryTypeRoundTripsBetweenTwoProcessesInPrivateNetns) {
  const std::string peer = std::string(PCVPC_BINARY_DIR) + "/tests/lcm_peer";
  const std::string url = "udpm://239.255.76.99:7699?ttl=0";
  const std::string script =
      "set -e; ip link set lo up; ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo; "
      "'" +
      peer + "' echo '" + url +
      "' 15 & echo_pid=$!; "
      "rc=0; '" +
      peer + "' send '" + url +
      "' 12 || rc=$?; kill $echo_pid 2>/dev/null || true; "
      "wait $echo_pid 2>/dev/null || true; exit $rc";
  const std::string script_path = ::testing::TempDir() + "pcvpc_udpm_roundtrip.sh";
  FILE* f = std::fopen(script_path.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs(script.c_str(), f);
  std::fclose(f);
  int rc = 0;
  const std::string out = run("unshare -n sh '" + script_path + "'", &rc);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("all 12 types round-tripped"), std::string::npos) << out;
}

}  // namespace
