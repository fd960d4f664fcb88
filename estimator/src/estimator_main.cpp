// pcvpc_estimator: velocity-attitude-feature estimator process (IMU, VELOCITY, HEADING, TAG ->
// STATE_ESTIMATE). Thin: flags, params, the node, the LCM runner.
#include <CLI/CLI.hpp>

#include "pcvpc/estimator/estimator_node.hpp"
#include "pcvpc/params/params.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/lcm_binding.hpp"

int main(int argc, char** argv) {
  CLI::App app{"PCVPC estimator: IMU + VELOCITY + HEADING + TAG -> STATE_ESTIMATE"};
  std::string lcm_url;
  std::string config;
  int rt_priority = 0;
  app.add_option("--lcm-url", lcm_url, "LCM URL (default: $LCM_DEFAULT_URL or udpm ttl=0)");
  app.add_option("--config", config, "estimator params YAML (default: built-in defaults)");
  app.add_option("--rt-priority", rt_priority, "SCHED_FIFO priority 1..99 (0: normal scheduling)")
      ->check(CLI::Range(0, 99));
  CLI11_PARSE(app, argc, argv);
  return pcvpc::params::runOrExit2([&]() {
    const auto params = pcvpc::params::loadParams<pcvpc::estimator::EstimatorParams>(config);
    pcvpc::estimator::EstimatorNode node(params);
    pcvpc::transport::setRealtimePriority(rt_priority, "estimator");
    return pcvpc::transport::runNodeOverLcm(node, pcvpc::transport::resolveLcmUrl(lcm_url));
  });
}
