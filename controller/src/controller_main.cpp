// pcvpc_controller: the PCVPC optimiser as an LCM process (subscribes STATE_ESTIMATE, publishes
// CONTROL at 20 Hz, MPC_PLAN, REFERENCE and NODE_HEALTH).
#include <CLI/CLI.hpp>

#include "pcvpc/controller/controller_node.hpp"
#include "pcvpc/params/params.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/lcm_binding.hpp"

int main(int argc, char** argv) {
  return pcvpc::params::runOrExit2([&]() -> int {
    CLI::App app{"PCVPC controller: perception-constrained visual predictive control"};
    std::string lcm_url;
    std::string config;
    int rt_priority = 0;
    app.add_option("--lcm-url", lcm_url, "LCM URL (default $LCM_DEFAULT_URL or udpm ttl=0)");
    app.add_option("--config", config, "controller params YAML (built-in defaults without it)");
    app.add_option("--rt-priority", rt_priority, "SCHED_FIFO priority 1..99 (0: normal scheduling)")
        ->check(CLI::Range(0, 99));
    try {
      app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
      return app.exit(e);
    }
    const auto params = pcvpc::params::loadParams<pcvpc::controller::ControllerParams>(config);
    pcvpc::controller::ControllerNode node(params);
    pcvpc::transport::setRealtimePriority(rt_priority, "controller");
    return pcvpc::transport::runNodeOverLcm(node, pcvpc::transport::resolveLcmUrl(lcm_url));
  });
}
