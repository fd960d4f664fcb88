#include "pcvpc/controller/command_output.hpp"

#include <algorithm>

namespace pcvpc::controller {

model::Input hoverInput(const OcpParams& bounds, double gravity) {
  model::Input u;
  u << std::clamp(gravity, bounds.thrust_min_m_s2, bounds.collectiveMax()), 0.0, 0.0, 0.0;
  return u;
}

void fillCommand(const model::Input& u_in, std::int8_t mode, const model::Input& hover,
                 control_cmd_t* cmd, std::int8_t phase) {
  model::Input u = u_in;
  if (!u.allFinite()) {
    u = hover;
    mode = control_cmd_t::MODE_FAILSAFE;
  }
  if (mode != control_cmd_t::MODE_VELOCITY_HOLD) phase = control_cmd_t::PHASE_NONE;
  cmd->thrust = u[0];
  for (int i = 0; i < 3; ++i) cmd->omega_b[i] = u[1 + i];
  cmd->mode = mode;
  cmd->failsafe_phase = phase;
}

}  // namespace pcvpc::controller
