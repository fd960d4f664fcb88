// pcvpc_bench NAME [args...]: runs one registered benchmark; its last output line is one JSON
// object.
#include <iostream>

#include "pcvpc/bench/bench.hpp"

int main(int argc, char** argv) {
  auto& reg = pcvpc::bench::benchRegistry();
  if (argc < 2 || reg.count(argv[1]) == 0) {
    std::cerr << "usage: pcvpc_bench NAME [args...]\nbenchmarks:\n";
    for (const auto& kv : reg)
      std::cerr << "  " << kv.first << "  " << kv.second.description << "\n";
    return argc < 2 ? 2 : 2;
  }
  return reg.at(argv[1]).fn(argc - 1, argv + 1);
}
