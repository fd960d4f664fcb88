// pcvpc_params_yaml: prints or writes the documented default config files.
//   pcvpc_params_yaml --component sim|perception|estimator|controller   (to stdout)
//   pcvpc_params_yaml --write DIR          (DIR/<component>.yaml for every component)
//   pcvpc_params_yaml --component C --load FILE   (every key as FILE sets it, for a diff)
#include <fstream>
#include <iostream>
#include <string>

#include "config_yaml.hpp"
#include "pcvpc/params/params.hpp"

namespace {

int usage() {
  std::cerr << "usage: pcvpc_params_yaml --component sim|perception|estimator|controller"
               " [--load FILE]\n"
               "       pcvpc_params_yaml --write DIR\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  return pcvpc::params::runOrExit2([&] {
    std::string component, write_dir, load_path;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (i + 1 >= argc) return usage();
      if (a == "--component") {
        component = argv[++i];
      } else if (a == "--write") {
        write_dir = argv[++i];
      } else if (a == "--load") {
        load_path = argv[++i];
      } else {
        return usage();
      }
    }
    if (!write_dir.empty()) {
      for (const auto& c : pcvpc::tools::configComponents()) {
        const std::string path = write_dir + "/" + c + ".yaml";
        std::ofstream out(path);
        out << pcvpc::tools::defaultConfigYaml(c);
        if (!out) {
          std::cerr << "error: cannot write " << path << "\n";
          return 1;
        }
        std::cout << "wrote " << path << "\n";
      }
      return 0;
    }
    if (component.empty()) return usage();
    std::cout << (load_path.empty() ? pcvpc::tools::defaultConfigYaml(component)
                                    : pcvpc::tools::loadedConfigYaml(component, load_path));
    return 0;
  });
}
