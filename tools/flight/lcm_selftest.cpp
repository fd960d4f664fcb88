// pcvpc_lcm_selftest [--lcm-url URL]: exit 0 when LCM can open the URL (for udpm this runs LCM's
// multicast self-test: a packet to the group must loop back), 1 otherwise.
#include <lcm/lcm-cpp.hpp>

#include <cstring>
#include <iostream>

#include "pcvpc/transport/channels.hpp"

int main(int argc, char** argv) {
  std::string flag;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--lcm-url") == 0 && i + 1 < argc) flag = argv[++i];
  }
  const std::string url = pcvpc::transport::resolveLcmUrl(flag);
  lcm::LCM lcm(url);
  if (!lcm.good()) {
    std::cerr << "LCM self-test failed for " << url << std::endl;
    return 1;
  }
  std::cout << "LCM ok: " << url << std::endl;
  return 0;
}
