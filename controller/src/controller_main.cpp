// pcvpc_controller: the PCVPC optimiser as an LCM process (subscribes STATE_ESTIMATE, publishes
// CONTROL at each solve and at 20 Hz, MPC_PLAN, REFERENCE and NODE_HEALTH).
#include <cstdint>
#include <memory>
#include <string>

#include "pcvpc/controller/controller_node.hpp"
#include "pcvpc/transport/node_main.hpp"

int main(int argc, char** argv) {
  using pcvpc::controller::ControllerParams;
  return pcvpc::transport::nodeMain<ControllerParams>(
      argc, argv, "controller",
      "PCVPC controller: perception-constrained visual predictive control",
      [](const ControllerParams& p, const std::string& lcm_url, std::int64_t flight_id) {
        auto node = std::make_unique<pcvpc::controller::ControllerNode>(p);
        // A controller respawned mid-flight resumes its flight's mission from this checkpoint.
        node->setMissionStore(std::make_shared<pcvpc::controller::FileMissionStore>(
            pcvpc::controller::FileMissionStore::defaultPath(lcm_url, flight_id)));
        return node;
      });
}
