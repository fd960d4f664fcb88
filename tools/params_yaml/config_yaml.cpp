#include "config_yaml.hpp"

#include <stdexcept>

#include "pcvpc/controller/controller_params.hpp"
#include "pcvpc/estimator/estimator_params.hpp"
#include "pcvpc/params/params.hpp"
#include "pcvpc/perception/perception_params.hpp"
#include "pcvpc/sim/sim_params.hpp"

namespace pcvpc::tools {
namespace {

struct Component {
  const char* name;
  const char* title;   // first line of the file's header comment
  const char* header;  // where the struct and its visit() live
};

const Component kComponents[] = {
    {"sim", "Simulator parameters, 3DR-Iris-like defaults of DESIGN §6",
     "sim/include/pcvpc/sim/sim_params.hpp"},
    {"perception", "Perception node (pcvpc_perception): AprilTag 3 detection + square-tag PnP",
     "perception/include/pcvpc/perception/perception_params.hpp"},
    {"estimator", "Velocity-attitude-feature estimator",
     "estimator/include/pcvpc/estimator/estimator_params.hpp"},
    {"controller", "PCVPC controller", "controller/include/pcvpc/controller/controller_params.hpp"},
};

const Component& find(const std::string& name) {
  for (const auto& c : kComponents) {
    if (name == c.name) return c;
  }
  throw std::invalid_argument("unknown component '" + name +
                              "' (sim, perception, estimator, controller)");
}

std::string fileHeader(const Component& c) {
  return std::string("# ") + c.title + " (" + c.header + ").\n" +
         "# Written by pcvpc_params_yaml from the struct's visit(), which declares every key once\n"
         "# with its range: change the struct, then run `build/bin/pcvpc_params_yaml --write "
         "config`.\n"
         "# Every key is optional (the value shown is the built-in default); unknown keys are "
         "rejected.\n"
         "# Keys equal the field names; units are in the names and the comments.\n\n";
}

template <class Params>
std::string body(const std::string& path) {
  const Params p = path.empty() ? Params() : params::loadParams<Params>(path);
  return params::toYaml(p);
}

std::string bodyOf(const std::string& component, const std::string& path) {
  if (component == "sim") return body<sim::SimParams>(path);
  if (component == "perception") return body<perception::PerceptionParams>(path);
  if (component == "estimator") return body<estimator::EstimatorParams>(path);
  return body<controller::ControllerParams>(path);
}

}  // namespace

const std::vector<std::string>& configComponents() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& c : kComponents) n.emplace_back(c.name);
    return n;
  }();
  return names;
}

std::string defaultConfigYaml(const std::string& component) {
  const Component& c = find(component);
  return fileHeader(c) + bodyOf(c.name, "");
}

std::string loadedConfigYaml(const std::string& component, const std::string& path) {
  const Component& c = find(component);
  return fileHeader(c) + bodyOf(c.name, path);
}

}  // namespace pcvpc::tools
