// The paper's central claim: the controller and estimator (and perception) never read ground
// truth. The source of those modules must not name the truth channel or type, and their nodes
// must not subscribe to it.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "pcvpc/controller/controller_node.hpp"
#include "pcvpc/estimator/estimator_node.hpp"
#include "pcvpc/perception/perception_node.hpp"
#include "pcvpc/sim/truth_channel.hpp"

namespace {

TEST(NoGroundTruth, FlightModulesNeverNameTheTruthChannelOrType) {
  int files = 0;
  for (const char* module : {"controller", "estimator", "perception"}) {
    const std::filesystem::path root = std::filesystem::path(PCVPC_SOURCE_DIR) / module;
    ASSERT_TRUE(std::filesystem::exists(root)) << root;
    for (const auto& e : std::filesystem::recursive_directory_iterator(root)) {
      if (!e.is_regular_file()) continue;
      std::ifstream f(e.path());
      std::stringstream ss;
      ss << f.rdbuf();
      const std::string text = ss.str();
      ++files;
      for (const char* forbidden : {"SIM_TRUTH", "truth_t", "truth_channel", "kSimTruth"}) {
        EXPECT_EQ(text.find(forbidden), std::string::npos) << e.path() << " mentions " << forbidden;
      }
    }
  }
  EXPECT_GT(files, 10);
}

TEST(NoGroundTruth, NodesDoNotSubscribeToTruth) {
  pcvpc::controller::ControllerNode c{pcvpc::controller::ControllerParams()};
  pcvpc::estimator::EstimatorNode e{pcvpc::estimator::EstimatorParams()};
  pcvpc::perception::PerceptionNode p{pcvpc::perception::PerceptionParams()};
  for (const pcvpc::transport::Node* n :
       {static_cast<pcvpc::transport::Node*>(&c), static_cast<pcvpc::transport::Node*>(&e),
        static_cast<pcvpc::transport::Node*>(&p)}) {
    for (const auto& ch : n->inputChannels()) {
      EXPECT_NE(ch, pcvpc::sim::kSimTruth) << n->name();
      EXPECT_EQ(ch.find("SIM_"), std::string::npos) << n->name() << " subscribes " << ch;
    }
  }
}

}  // namespace
