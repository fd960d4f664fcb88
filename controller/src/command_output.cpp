#include "pcvpc/controller/command_output.hpp"

#include <algorithm>

namespace pcvpc::controller {

model::Input hoverInput(const OcpParams& bounds, double gravity) {
  model::Input u;
  u << std::clamp(gravity, bounds.thrust_min_m_s2, bounds.collectiveMax()), 0.0, 0.0, 0.0;
  return u;
}

void fillCommand(const model::Input& u_in, std::int8_t mode, const model::Input& hover,
                 control_cmd_t* cmd) {
  model::Input u = u_in;
  if (!u.allFinite()) {
    u = hover;
    mode = control_cmd_t::MODE_FAILSAFE;
  }
  cmd->thrust = u[0];
  for (int i = 0; i < 3; ++i) cmd->omega_b[i] = u[1 + i];
  cmd->mode = mode;
}

}  // namespace pcvpc::controller
