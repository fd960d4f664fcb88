#pragma once
/// @file
/// What a controller writes into CONTROL, for both controllers (ControllerNode,
/// IbvsControllerNode).
///
/// In MODE_IDLE and MODE_FAILSAFE the autopilot flies its own law on its own estimate (hover
/// hold; its last resort — DESIGN §11) and ignores the command's thrust and rates. The controller
/// then sends level hover thrust and zero rates: advisory only, for logs and tools, and never an
/// attitude law on an estimate that may be frozen. MODE_MPC, MODE_PLAN_HOLD and
/// MODE_VELOCITY_HOLD (the controller's own failsafe, velocity_hold.hpp) carry thrust and rates
/// that the autopilot follows.

#include "pcvpc/control_cmd_t.hpp"
#include "pcvpc/controller/controller_params.hpp"
#include "pcvpc/model/pcvpc_model.hpp"

namespace pcvpc::controller {

/// Level hover: c = g clamped to the OCP's thrust bounds, ω = 0.
model::Input hoverInput(const OcpParams& bounds, double gravity = model::kGravity);

/// Writes u, mode and failsafe_phase (control_cmd_t::PHASE_*, PHASE_NONE outside
/// MODE_VELOCITY_HOLD) into cmd. A non-finite u is never published: it becomes `hover` in
/// MODE_FAILSAFE with PHASE_NONE.
void fillCommand(const model::Input& u, std::int8_t mode, const model::Input& hover,
                 control_cmd_t* cmd, std::int8_t phase = control_cmd_t::PHASE_NONE);

}  // namespace pcvpc::controller
