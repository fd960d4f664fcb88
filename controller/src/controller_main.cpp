// pcvpc_controller: the PCVPC optimiser as an LCM process (subscribes STATE_ESTIMATE, publishes
// CONTROL at each solve and at 20 Hz, MPC_PLAN, REFERENCE and NODE_HEALTH).
#include <memory>
#include <string>

#include "pcvpc/controller/controller_node.hpp"
#include "pcvpc/transport/node_main.hpp"

int main(int argc, char** argv) {
  using pcvpc::controller::ControllerParams;
  return pcvpc::transport::nodeMain<ControllerParams>(
      argc, argv, "controller",
      "PCVPC controller: perception-constrained visual predictive control",
      [](const ControllerParams& p, const std::string& lcm_url) {
        auto node = std::make_unique<pcvpc::controller::ControllerNode>(p);
        // A controller respawned mid-flight resumes the mission from this checkpoint.
        node->setMissionStore(std::make_shared<pcvpc::controller::FileMissionStore>(
            pcvpc::controller::FileMissionStore::defaultPath(lcm_url)));
        return node;
      });
}
