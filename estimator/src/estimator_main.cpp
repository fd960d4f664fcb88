// pcvpc_estimator: velocity-attitude-feature estimator process (IMU, VELOCITY, HEADING, TAG ->
// STATE_ESTIMATE).
#include <memory>

#include "pcvpc/estimator/estimator_node.hpp"
#include "pcvpc/transport/node_main.hpp"

int main(int argc, char** argv) {
  using pcvpc::estimator::EstimatorParams;
  return pcvpc::transport::nodeMain<EstimatorParams>(
      argc, argv, "estimator", "PCVPC estimator: IMU + VELOCITY + HEADING + TAG -> STATE_ESTIMATE",
      [](const EstimatorParams& p) {
        return std::make_unique<pcvpc::estimator::EstimatorNode>(p);
      });
}
