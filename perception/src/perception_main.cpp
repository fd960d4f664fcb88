// pcvpc_perception: CAMERA -> AprilTag detection + PnP -> TAG (one message per frame).
#include <CLI/CLI.hpp>

#include "pcvpc/params/params.hpp"
#include "pcvpc/perception/perception_node.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/lcm_binding.hpp"

int main(int argc, char** argv) {
  CLI::App app{"pcvpc_perception: AprilTag detection and PnP on CAMERA, publishes TAG"};
  std::string lcm_url, config;
  int rt_priority = 0;
  app.add_option("--lcm-url", lcm_url, "LCM URL (default $LCM_DEFAULT_URL or udpm ttl=0)");
  app.add_option("--config", config, "perception params YAML (config/perception.yaml)");
  app.add_option("--rt-priority", rt_priority, "SCHED_FIFO priority 1..99 (0: normal scheduling)")
      ->check(CLI::Range(0, 99));
  CLI11_PARSE(app, argc, argv);
  return pcvpc::params::runOrExit2([&] {
    const auto params = pcvpc::params::loadParams<pcvpc::perception::PerceptionParams>(config);
    pcvpc::perception::PerceptionNode node(params, &pcvpc::transport::wallUtime);
    pcvpc::transport::setRealtimePriority(rt_priority, "perception");
    return pcvpc::transport::runNodeOverLcm(node, pcvpc::transport::resolveLcmUrl(lcm_url));
  });
}
