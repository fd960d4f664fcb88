#pragma once
/// @file
/// Classical image-based visual servoing (IBVS) for one point feature (Chaumette & Hutchinson
/// 2006, "Visual servo control, Part I"): the baseline controller beside PCVPC, flown in the same
/// harness to show what the predictive controller adds.
///
/// The law works in the "virtual camera" V of the reference generator: the real camera rotated to
/// the attitude it would have at an identity body attitude (R_wv = R(q_bc)), so V translates with
/// the vehicle but never rotates and the body's roll/pitch (used for acceleration) do not disturb
/// the image error. In V, for the tag centre with image coordinates s = [n_v]_z, bearing n_v,
/// depth Z = d·n_z,v and distance d:
///
///   ṡ = L_v(s, Z) v_v                     (L_v: translational 2×3 block of the point interaction
///                                           matrix, model::pointInteractionMatrix)
///   ḋ = −n_vᵀ v_v
///   v_v = −λ L_v⁺ (s − s*) + λ_d (d − d*) n_v
///
/// L_v n_v = 0 (moving along the ray leaves the image unchanged) and L_v⁺ maps into the row space
/// of L_v, orthogonal to n_v, so the two loops are exactly decoupled: ṡ = −λ (s − s*),
/// ḋ = −λ_d (d − d*). The commanded world velocity v_cmd = R_wv v_v (feedback part limited to
/// max_feedback_speed_mps) + v* (reference velocity, trajectory tracking) is tracked by a simple
/// velocity controller: a = k_v (v_cmd − v_w) + a*, thrust direction a − g_w, collective thrust
/// c = (a − g_w)·z_b, body rates from the attitude error to the attitude of that thrust direction
/// with the heading that faces the landmark (from the estimated bearing).

#include <Eigen/Core>

#include "pcvpc/controller/controller_params.hpp"
#include "pcvpc/controller/reference_generator.hpp"

namespace pcvpc::controller {

using Vec6 = Eigen::Matrix<double, 6, 1>;

/// Gains and limits of the IBVS baseline. Defaults are used by the ibvs-baseline experiment.
struct IbvsParams {
  double lambda_per_s = 1.0;
  double lambda_d_per_s = 0.8;
  double max_feedback_speed_mps = 3.0;
  double k_v_per_s = 2.5;
  double max_accel_m_s2 = 4.0;
  double max_vertical_accel_m_s2 = 3.0;
  double k_att_per_s = 8.0;
  double k_yaw_per_s = 3.0;
  bool feedforward = true;
  double rate_hz = 50.0;

  template <class V>
  void visit(V& v) {
    v.field("lambda_per_s", lambda_per_s, 0.0, 20.0, "image-error gain λ, ṡ = −λ (s − s*) [1/s]");
    v.field("lambda_d_per_s", lambda_d_per_s, 0.0, 20.0,
            "distance gain λ_d, ḋ = −λ_d (d − d*) [1/s]");
    v.field("max_feedback_speed_mps", max_feedback_speed_mps, 0.0, 30.0,
            "limit on |R_wv v_v|, the visual feedback part [m/s]");
    v.field("k_v_per_s", k_v_per_s, 0.0, 50.0, "velocity loop gain [1/s]");
    v.field("max_accel_m_s2", max_accel_m_s2, 0.0, 50.0,
            "horizontal acceleration limit of the feedback part [m/s²]");
    v.field("max_vertical_accel_m_s2", max_vertical_accel_m_s2, 0.0, 50.0,
            "vertical acceleration limit of the feedback part [m/s²]");
    v.field("k_att_per_s", k_att_per_s, 0.0, 100.0, "roll/pitch attitude gain [1/s]");
    v.field("k_yaw_per_s", k_yaw_per_s, 0.0, 100.0, "heading gain [1/s]");
    v.flag("feedforward", feedforward,
           "trajectory tracking: add the reference's v*, a* and heading rate (the same virtual "
           "camera references the PCVPC controller uses)");
    v.field("rate_hz", rate_hz, 1.0, 1000.0, "CONTROL rate [Hz]");
  }
};

/// Classical 6-DOF IBVS for one point: v_c = −λ L⁺ (s − s*) with L = L(s, Z) the interaction
/// matrix at the current feature (ViSP's vpServo EYEINHAND_CAMERA with CURRENT interaction).
/// Returns the camera twist (v [m/s], ω [rad/s]) in the camera frame.
Vec6 ibvsCameraTwist(const model::Vec2& s, const model::Vec2& s_star, double Z, double lambda);

/// Translational IBVS in a non-rotating camera with a distance loop:
/// v = −λ L_v⁺ (s − s*) + λ_d (d − d*) n, with L_v the translational 2×3 block of L(s, Z) and n the
/// unit bearing of the point. Returns v in that camera's frame [m/s].
model::Vec3 ibvsTranslationalVelocity(const model::Vec2& s, const model::Vec2& s_star, double Z,
                                      const model::Vec3& n, double d, double d_star, double lambda,
                                      double lambda_d);

/// The IBVS + velocity-controller law, stateless (one command from one estimate).
class IbvsLaw {
 public:
  IbvsLaw(const IbvsParams& params, const ControllerParams& controller_params);

  struct Output {
    model::Input u;            ///< [c m/s², ω_b rad/s], within the OCP bounds
    model::Vec2 s_v;           ///< virtual-camera image coordinates of the estimate [-]
    model::Vec2 s_star;        ///< reference [-]
    double d = 0, d_star = 0;  ///< distance and its reference [m]
    model::Vec3 v_cmd_w;       ///< commanded velocity [m/s]
    model::Vec3 a_cmd_w;       ///< commanded acceleration [m/s²]
    double yaw_cmd_rad = 0;
  };
  /// Command for the estimate (v_w, q_wb, q_cl, d) with the reference node `ref_k` of `ref`.
  Output command(const model::Vec3& v_w, const model::Quat& q_wb, const model::Quat& q_cl, double d,
                 const HorizonReference& ref, int ref_k = 0) const;

  const IbvsParams& params() const { return params_; }

 private:
  IbvsParams params_;
  ControllerParams cp_;
  double gravity_;
};

}  // namespace pcvpc::controller
