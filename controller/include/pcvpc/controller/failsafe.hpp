#pragma once
/// @file
/// Failsafe command when the MPC cannot be trusted (stale estimate, lost feature): level the
/// vehicle and hold zero velocity with a P law on the estimated velocity and attitude. There is no
/// position, so the vehicle drifts slowly; that is the best possible without the feature.

#include "pcvpc/control_cmd_t.hpp"
#include "pcvpc/controller/controller_params.hpp"
#include "pcvpc/model/pcvpc_model.hpp"

namespace pcvpc::controller {

class FailsafeLaw {
 public:
  FailsafeLaw(const FailsafeParams& params, const OcpParams& bounds,
              double gravity = model::kGravity);

  /// Command from the estimated velocity v_w [m/s] and attitude q_wb: desired acceleration
  /// a = −k_v v_w (horizontal part limited to max_accel), thrust along a − g_w projected to keep
  /// the vertical component, body rates = −k_att · quatErrorVector(q_wb, q_des) with q_des the
  /// attitude of that thrust at the current heading. Thrust and rates clamped to the OCP bounds.
  model::Input command(const Vec3& v_w, const model::Quat& q_wb) const;
  /// Level hover thrust with zero rates (no usable estimate at all).
  model::Input hover() const;
  /// The failsafe for an estimate age_s old: command() while it is at most max_estimate_age_s
  /// old, hover() beyond.
  model::Input forAge(double age_s, const Vec3& v_w, const model::Quat& q_wb) const;
  /// Writes u and mode into cmd; a non-finite u becomes hover() in MODE_FAILSAFE.
  void fill(const model::Input& u, std::int8_t mode, control_cmd_t* cmd) const;

 private:
  FailsafeParams params_;
  OcpParams bounds_;
  double gravity_;
};

}  // namespace pcvpc::controller
