// A tiny binary with a representative params struct, to test exit codes and messages of config
// errors exactly as a node main sees them (declared once in visit(), loaded by FieldReader):
// params_probe [CONFIG] prints "ok ..." and exits 0.
#include <iostream>

#include "pcvpc/params/params.hpp"

namespace {
struct MotorParams {
  double tau_up_s = 0.0125;
  template <class V>
  void visit(V& v) {
    v.field("tau_up_s", tau_up_s, 1e-4, 1.0, "time constant, spin-up [s]");
  }
};
struct ProbeParams {
  double mass_kg = 1.5;
  int rate_hz = 200;
  bool enabled = true;
  std::string mode = "slsqp";
  Eigen::Vector3d p_cb_b{0.1, 0, 0.05};
  Eigen::Quaterniond q_bc{0.5, -0.5, 0.5, -0.5};
  double yaw_rad = 0.0;
  MotorParams motor;
  template <class V>
  void visit(V& v) {
    v.field("mass_kg", mass_kg, 0.1, 20.0, "[kg]");
    v.field("rate_hz", rate_hz, 1, 10000, "[Hz]");
    v.flag("enabled", enabled, "switch");
    v.choice("mode", mode, {"slsqp", "ccsaq"}, "algorithm");
    v.field("p_cb_b", p_cb_b, -1.0, 1.0, "[m]");
    v.quaternion("q_bc", q_bc, "camera -> body");
    v.degrees("yaw_deg", yaw_rad, -180.0, 180.0, "heading [deg]");
    v.section("motor", motor, "rotor");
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
