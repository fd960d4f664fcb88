// pcvpc_perception: CAMERA -> AprilTag detection + PnP -> TAG (one message per frame).
#include <memory>

#include "pcvpc/perception/perception_node.hpp"
#include "pcvpc/transport/node_main.hpp"

int main(int argc, char** argv) {
  using pcvpc::perception::PerceptionParams;
  return pcvpc::transport::nodeMain<PerceptionParams>(
      argc, argv, "perception",
      "pcvpc_perception: AprilTag detection and PnP on CAMERA, publishes TAG",
      [](const PerceptionParams& p) {
        return std::make_unique<pcvpc::perception::PerceptionNode>(
            p, [] { return pcvpc::transport::processClock().now(); });
      });
}
