// pcvpc_experiment NAME --out DIR [--trials N] [--jobs J] [--seed S] [--config FILE]
//                  [--speeds 6,7,8] [--quick]
// The paper's experiments on the lockstep runner (full camera → AprilTag → estimator → NMPC loop),
// trials in parallel. Writes DIR/summary.json (a `rows` list), DIR/summary.md, CSVs and PNG plots.
#include <CLI/CLI.hpp>

#include <iostream>

#include "pcvpc/params/params.hpp"
#include "pcvpc/runner/experiment.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Run one of the paper's experiments"};
  std::string name, config;
  pcvpc::runner::ExperimentOptions opt;
  app.add_option("name", name, "experiment")
      ->required()
      ->check(CLI::IsMember(pcvpc::runner::experimentNames()));
  app.add_option("--out", opt.out_dir, "output directory")->required();
  app.add_option("--trials", opt.trials, "trials per row (default: the experiment's)")
      ->check(CLI::Range(1, 1000));
  app.add_option("--jobs", opt.jobs, "parallel trials (default: number of cores)")
      ->check(CLI::Range(1, 256));
  app.add_option("--seed", opt.seed, "base seed");
  app.add_option("--config", config,
                 "stack params YAML (sections sim, perception, estimator, controller, lockstep)");
  app.add_option("--speeds", opt.speeds, "speed list [m/s]")->delimiter(',');
  app.add_flag("--quick", opt.quick, "reduced form (tests)");
  CLI11_PARSE(app, argc, argv);
  return pcvpc::params::runOrExit2([&] {
    opt.stack = pcvpc::params::loadParams<pcvpc::runner::StackParams>(config);
    return pcvpc::runner::runExperiment(name, opt);
  });
}
