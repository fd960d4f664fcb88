// pcvpc_mavlink: the stack ↔ a PX4-style autopilot over MAVLink 2 (docs/mavlink.md). Subscribes
// CONTROL and STATE_ESTIMATE, publishes IMU, VELOCITY, HEADING, AUTOPILOT_STATUS and NODE_HEALTH.
// Exits 0 on SIGINT/SIGTERM, 1 on an LCM failure, 2 on a bad flag, config or link address.
#include <CLI/CLI.hpp>

#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include "pcvpc/mavlink/bridge_node.hpp"
#include "pcvpc/params/params.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/flight.hpp"
#include "pcvpc/transport/lcm_binding.hpp"

int main(int argc, char** argv) {
  namespace tr = pcvpc::transport;
  namespace mv = pcvpc::mavlink;
  CLI::App app{"pcvpc_mavlink: the stack <-> a PX4-style autopilot over MAVLink 2"};
  std::string link_url, lcm_url, config, hover_thrust, velocity_input, velocity_output;
  bool arm = false;
  std::int64_t flight_id = 0;
  int rt_priority = 0;
  app.add_option("--mavlink", link_url,
                 "udp://HOST:PORT (send to), udpin://[HOST]:PORT (listen, reply to the sender) or "
                 "serial:DEVICE:BAUD (e.g. serial:/dev/ttyACM0:921600)")
      ->required();
  app.add_flag("--arm", arm,
               "arm the autopilot and switch it to OFFBOARD once the controller reports armed "
               "(without it the bridge never arms nor changes mode)");
  app.add_option("--config", config, "bridge params YAML (built-in defaults without it)");
  app.add_option("--hover-thrust", hover_thrust,
                 "normalised hover thrust (PX4 MPC_THR_HOVER), over the config's");
  app.add_option("--velocity-input", velocity_input, "odometry | none, over the config's");
  app.add_option("--velocity-output", velocity_output,
                 "vision_speed | odometry | none, over the config's");
  app.add_option("--lcm-url", lcm_url, "LCM URL (default $LCM_DEFAULT_URL or udpm ttl=0)");
  app.add_option(
      "--flight-id", flight_id,
      "this flight's id, stamped on every message; CONTROL and STATE_ESTIMATE of other "
      "flights are dropped (default $PCVPC_FLIGHT_ID; 0 or unset: a random id, printed)");
  app.add_option("--rt-priority", rt_priority, "SCHED_FIFO priority 1..99 (0: normal scheduling)")
      ->check(CLI::Range(0, 99));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  return pcvpc::params::runOrExit2([&]() -> int {
    mv::BridgeParams params = pcvpc::params::loadParams<mv::BridgeParams>(config);
    // Command-line values over the file's, checked like the file's.
    std::string overrides;
    if (!hover_thrust.empty()) overrides += "hover_thrust: " + hover_thrust + "\n";
    if (!velocity_input.empty()) overrides += "velocity_input: " + velocity_input + "\n";
    if (!velocity_output.empty()) overrides += "velocity_output: " + velocity_output + "\n";
    if (!overrides.empty()) {
      params = pcvpc::params::overlayParamsFromString(params, overrides, "command line");
    }
    std::unique_ptr<mv::Link> link;
    try {
      link = mv::openLink(mv::parseLinkAddress(link_url));
    } catch (const std::exception& e) {
      throw pcvpc::params::ConfigError(e.what());
    }
    // The autopilot side announces the flight: without a configured id the bridge draws one,
    // as the simulator does (transport/flight.hpp).
    tr::FlightId flight = tr::kNoFlight;
    try {
      flight = tr::resolveFlightId(flight_id);
    } catch (const std::invalid_argument& e) {
      throw pcvpc::params::ConfigError(e.what());
    }
    if (flight == tr::kNoFlight) flight = tr::randomFlightId();
    std::cout << "mavlink: flight id " << flight << std::endl;
    std::cerr << "mavlink: link " << link->describe() << (arm ? ", --arm" : ", no --arm")
              << ", hover_thrust " << params.hover_thrust << ", velocity in "
              << params.velocity_input << " / out " << params.velocity_output << std::endl;
    mv::MavlinkBridgeNode node(params, arm, std::move(link));
    tr::setRealtimePriority(rt_priority, "mavlink");
    tr::RunOptions options;
    options.flight_id = flight;
    return tr::runNodeOverLcm(node, tr::resolveLcmUrl(lcm_url), options);
  });
}
