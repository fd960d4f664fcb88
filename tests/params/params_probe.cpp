// A tiny binary with a representative params struct, to test exit codes and messages of config
// errors exactly as a node main sees them: params_probe [CONFIG] prints "ok ..." and exits 0.
#include <iostream>

#include "pcvpc/params/params.hpp"

namespace {
struct MotorParams {
  double tau_up_s = 0.0125;  ///< [s]
  void load(pcvpc::params::ParamReader& r) { r.read("tau_up_s", tau_up_s, 1e-4, 1.0); }
};
struct ProbeParams {
  double mass_kg = 1.5;  ///< [kg]
  int rate_hz = 200;     ///< [Hz]
  bool enabled = true;
  std::string mode = "slsqp";
  Eigen::Vector3d p_cb_b{0.1, 0, 0.05};  ///< [m]
  Eigen::Quaterniond q_bc{0.5, -0.5, 0.5, -0.5};
  double yaw_rad = 0.0;
  MotorParams motor;
  void load(pcvpc::params::ParamReader& r) {
    r.read("mass_kg", mass_kg, 0.1, 20.0);
    r.read("rate_hz", rate_hz, 1, 10000);
    r.read("enabled", enabled);
    r.read("mode", mode, {"slsqp", "ccsaq"});
    r.read("p_cb_b", p_cb_b, -1.0, 1.0);
    r.readQuaternion("q_bc", q_bc);
    r.readDegrees("yaw_deg", yaw_rad, -180.0, 180.0);
    r.section("motor", [&](pcvpc::params::ParamReader& m) { motor.load(m); });
  }
};
}  // namespace

int main(int argc, char** argv) {
  return pcvpc::params::runOrExit2([&] {
    const auto p = pcvpc::params::loadParams<ProbeParams>(argc > 1 ? argv[1] : "");
    std::cout << "ok mass_kg=" << p.mass_kg << " rate_hz=" << p.rate_hz
              << " tau_up_s=" << p.motor.tau_up_s << " yaw_rad=" << p.yaw_rad << std::endl;
    return 0;
  });
}
