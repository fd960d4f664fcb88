#pragma once
/// @file
/// The IBVS baseline as a node. It receives only STATE_ESTIMATE (velocity, attitude, bearing,
/// distance: never a position) and publishes CONTROL (and REFERENCE, so evaluation can follow the
/// mission clock).

#include <cstdint>
#include <string>
#include <vector>

#include "pcvpc/control_cmd_t.hpp"
#include "pcvpc/controller/command_output.hpp"
#include "pcvpc/controller/controller_params.hpp"
#include "pcvpc/controller/ibvs/ibvs_law.hpp"
#include "pcvpc/controller/reference_generator.hpp"
#include "pcvpc/reference_t.hpp"
#include "pcvpc/state_estimate_t.hpp"
#include "pcvpc/transport/node.hpp"

namespace pcvpc::controller {

/// The IBVS controller as a node named "controller" (it replaces the PCVPC controller through
/// runner::TrialConfig::controller_factory). Inputs: STATE_ESTIMATE only. Outputs at rate_hz:
/// CONTROL (MODE_MPC for an IBVS command — the message has no dedicated mode —, MODE_FAILSAFE
/// when the estimate is stale or the feature invalid, handing the vehicle to the autopilot's
/// failsafe, MODE_IDLE until the mission clock runs) and, once the mission clock runs (from the
/// first estimate that readyToArm() accepts, as the PCVPC controller arms), REFERENCE. The thrust
/// and rates of IDLE and FAILSAFE commands are advisory level hover (command_output.hpp).
class IbvsControllerNode : public transport::Node {
 public:
  IbvsControllerNode(const IbvsParams& params, const ControllerParams& controller_params);

  std::string name() const override { return "controller"; }
  std::vector<std::string> inputChannels() const override;
  void receive(const std::string& channel, const void* data, int size, std::int64_t now_utime,
               transport::Publisher& out) override;
  std::int64_t tickPeriodUs() const override;
  void tick(std::int64_t now_utime, transport::Publisher& out) override;
  const transport::InputCounters& counters() const override { return counters_; }

  /// The command tick() publishes at now_utime (fills `ref_msg` when the mission runs).
  control_cmd_t commandAt(std::int64_t now_utime);
  std::int64_t commands() const { return commands_; }
  const IbvsLaw& law() const { return law_; }

 private:
  IbvsParams params_;
  ControllerParams cp_;
  IbvsLaw law_;
  ReferenceGenerator refgen_;
  model::Input hover_;  // advisory content of IDLE / FAILSAFE commands
  transport::InputCounters counters_;
  bool has_estimate_ = false;
  state_estimate_t last_{};
  std::int64_t last_arrival_utime_ = 0;  // node clock when last_ arrived [us]
  bool mission_started_ = false;
  std::int64_t mission_t0_utime_ = 0;
  HorizonReference ref_;
  reference_t ref_msg_;
  bool ref_pending_ = false;
  std::int64_t commands_ = 0;
};

}  // namespace pcvpc::controller
