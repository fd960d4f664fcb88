// `pcvpc_bench model`: cost of the model kernels the controller calls in its inner loop.
// Each sample is the mean over a batch of calls (a single call is shorter than the clock's
// resolution), so the percentiles are over batches. Prints ns per call, JSON last line.

#include <cstdio>
#include <random>
#include <vector>

#include "pcvpc/bench/bench.hpp"
#include "pcvpc/model/bearing.hpp"
#include "pcvpc/model/pcvpc_model.hpp"

namespace {

using namespace pcvpc::model;

struct Case {
  State x;
  Input u;
};

std::vector<Case> randomCases(int count) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<Case> cases;
  for (int i = 0; i < count; ++i) {
    const Quat q_wb = Quat(g(rng), g(rng), g(rng), g(rng)).normalized();
    const Quat q_cl = bearingQuatFromVector(Vec3(g(rng) * 0.3, g(rng) * 0.3, 1.0));
    cases.push_back({packState(Vec3(g(rng), g(rng), g(rng)), q_wb, q_cl, 1.5 + 13.5 * uni(rng)),
                     packInput(5.0 + 10.0 * uni(rng), Vec3(g(rng), g(rng), g(rng)))});
  }
  return cases;
}

/// Runs `fn(case)` in batches and returns ns per call per batch.
template <class Fn>
pcvpc::bench::Samples timeBatches(const std::vector<Case>& cases, int batches, int batch_size,
                                  const Fn& fn) {
  pcvpc::bench::Samples ns;
  for (int b = 0; b < batches; ++b) {
    pcvpc::bench::Stopwatch sw;
    for (int i = 0; i < batch_size; ++i) fn(cases[(b * batch_size + i) % cases.size()]);
    ns.add(sw.elapsedUs() * 1e3 / batch_size);
  }
  return ns;
}

}  // namespace

PCVPC_REGISTER_BENCH(model, "PcvpcModel f, jacobians and stepWithSensitivities [ns per call]") {
  pcvpc::bench::pinToOneCore();
  const PcvpcModel model;
  const std::vector<Case> cases = randomCases(64);
  volatile double sink = 0.0;
  const double dt = 0.05;

  auto f = [&](const Case& c) { sink = sink + model.f(c.x, c.u)[11]; };
  auto jac = [&](const Case& c) {
    StateJacobian A;
    InputJacobian B;
    model.jacobians(c.x, c.u, &A, &B);
    sink = sink + A(7, 11) + B(8, 1);
  };
  auto step = [&](const Case& c) { sink = sink + model.step(c.x, c.u, dt)[11]; };
  auto sens = [&](const Case& c) {
    StateJacobian Phi;
    InputJacobian Gamma;
    const State xn = model.stepWithSensitivities(c.x, c.u, dt, &Phi, &Gamma);
    sink = sink + xn[11] + Phi(7, 11) + Gamma(8, 1);
  };
  // Warm up caches and the CPU clock.
  timeBatches(cases, 50, 1000, sens);

  const auto t_f = timeBatches(cases, 300, 2000, f);
  const auto t_jac = timeBatches(cases, 300, 1000, jac);
  const auto t_step = timeBatches(cases, 300, 1000, step);
  const auto t_sens = timeBatches(cases, 300, 500, sens);

  std::printf("%-22s %10s %10s\n", "kernel", "p50 [ns]", "p99 [ns]");
  std::printf("%-22s %10.1f %10.1f\n", "f", t_f.percentile(50), t_f.percentile(99));
  std::printf("%-22s %10.1f %10.1f\n", "jacobians", t_jac.percentile(50), t_jac.percentile(99));
  std::printf("%-22s %10.1f %10.1f\n", "step", t_step.percentile(50), t_step.percentile(99));
  std::printf("%-22s %10.1f %10.1f\n", "stepWithSensitivities", t_sens.percentile(50),
              t_sens.percentile(99));
  std::printf("(batch means; one rollout of 20 steps with sensitivities ≈ %.1f us)\n",
              20.0 * t_sens.percentile(50) * 1e-3);

  pcvpc::bench::JsonLine j;
  j.add("bench", std::string("model"))
      .add("f_p50_ns", t_f.percentile(50))
      .add("f_p99_ns", t_f.percentile(99))
      .add("jacobians_p50_ns", t_jac.percentile(50))
      .add("jacobians_p99_ns", t_jac.percentile(99))
      .add("step_p50_ns", t_step.percentile(50))
      .add("step_p99_ns", t_step.percentile(99))
      .add("step_sens_p50_ns", t_sens.percentile(50))
      .add("step_sens_p99_ns", t_sens.percentile(99))
      .add("peak_rss_mb", pcvpc::bench::peakRssMb());
  j.print();
  return 0;
}
