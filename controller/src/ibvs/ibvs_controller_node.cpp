#include "pcvpc/controller/ibvs/ibvs_controller_node.hpp"

#include <algorithm>
#include <cmath>

#include "pcvpc/controller/controller_node.hpp"
#include "pcvpc/controller/estimate_acceptance.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"

namespace pcvpc::controller {

using model::Quat;
using model::Vec3;

// ------------------------------------------------------------------------------------------------
IbvsControllerNode::IbvsControllerNode(const IbvsParams& params,
                                       const ControllerParams& controller_params)
    : params_(params),
      cp_(controller_params),
      law_(params, controller_params),
      refgen_(controller_params.mission, controller_params.camera_mount),
      hover_(hoverInput(controller_params.ocp)) {}

std::vector<std::string> IbvsControllerNode::inputChannels() const {
  return {transport::kStateEstimate};
}

std::int64_t IbvsControllerNode::tickPeriodUs() const {
  return static_cast<std::int64_t>(std::llround(1e6 / params_.rate_hz));
}

void IbvsControllerNode::receive(const std::string& channel, const void* data, int size,
                                 std::int64_t now_utime, transport::Publisher& /*out*/) {
  if (channel != transport::kStateEstimate) return;
  const auto est = transport::decodeChecked<state_estimate_t>(data, size, now_utime, &counters_);
  if (!est) return;
  if (!acceptEstimate(*est, has_estimate_ ? &last_ : nullptr, &counters_)) return;
  last_ = *est;
  last_arrival_utime_ = now_utime;
  has_estimate_ = true;
  if (!mission_started_ && readyToArm(*est, cp_.arming)) {  // as the PCVPC controller arms
    mission_started_ = true;
    mission_t0_utime_ =
        estimateTimeOnNodeClock(est->utime, now_utime, std::llround(1e6 * cp_.stale_timeout_s));
  }
}

control_cmd_t IbvsControllerNode::commandAt(std::int64_t now_utime) {
  control_cmd_t cmd{};
  cmd.utime = now_utime;
  model::Input u = hover_;
  std::int8_t mode = control_cmd_t::MODE_IDLE;
  if (has_estimate_ && mission_started_) {
    cmd.estimate_utime = last_.utime;
    // Age from the arrival on this node's clock (as the PCVPC controller measures it).
    const double age_s = 1e-6 * static_cast<double>(now_utime - last_arrival_utime_);
    const Vec3 v_w = Eigen::Map<const Vec3>(last_.v_w);
    const Quat q_wb = model::fromWxyz(last_.q_wb).normalized();
    const double t_mission =
        std::max(0.0, 1e-6 * static_cast<double>(now_utime - mission_t0_utime_));
    // A stale estimate, a lost feature or an unusable reference: the autopilot's failsafe flies
    // (u stays the advisory hover).
    mode = control_cmd_t::MODE_FAILSAFE;
    if (age_s <= cp_.stale_timeout_s && last_.feature_valid &&
        refgen_.generate(t_mission, 1, cp_.ocp.dt_s, &ref_)) {
      const IbvsLaw::Output o =
          law_.command(v_w, q_wb, model::fromWxyz(last_.q_cl), last_.distance, ref_, 0);
      u = o.u;
      mode = control_cmd_t::MODE_MPC;
      ControllerNode::toReferenceMessage(ref_, now_utime, cp_.ocp.dt_s, t_mission,
                                         refgen_.profileCheck(), &ref_msg_);
      ref_pending_ = transport::allFinite(ref_msg_);
    }
  }
  fillCommand(u, mode, hover_, &cmd);
  return cmd;
}

void IbvsControllerNode::tick(std::int64_t now_utime, transport::Publisher& out) {
  const control_cmd_t cmd = commandAt(now_utime);
  ++commands_;
  out.publish(transport::kControl, cmd);
  if (ref_pending_) {
    out.publish(transport::kReference, ref_msg_);
    ref_pending_ = false;
  }
}

}  // namespace pcvpc::controller
