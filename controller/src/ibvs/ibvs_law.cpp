#include "pcvpc/controller/ibvs/ibvs_law.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "pcvpc/model/bearing.hpp"
#include "pcvpc/model/interaction.hpp"
#include "pcvpc/params/params.hpp"

namespace pcvpc::controller {

using model::Quat;
using model::Vec2;
using model::Vec3;

Vec6 ibvsCameraTwist(const Vec2& s, const Vec2& s_star, double Z, double lambda) {
  const Eigen::Matrix<double, 2, 6> L = model::pointInteractionMatrix(s.x(), s.y(), Z);
  // L⁺ = Lᵀ (L Lᵀ)⁻¹ (L has full row rank 2 for a finite Z).
  const Eigen::Matrix<double, 6, 2> L_pinv = L.transpose() * (L * L.transpose()).inverse();
  return -lambda * L_pinv * (s - s_star);
}

Vec3 ibvsTranslationalVelocity(const Vec2& s, const Vec2& s_star, double Z, const Vec3& n, double d,
                               double d_star, double lambda, double lambda_d) {
  const Eigen::Matrix<double, 2, 3> Lv =
      model::pointInteractionMatrix(s.x(), s.y(), Z).leftCols<3>();
  const Eigen::Matrix<double, 3, 2> Lv_pinv = Lv.transpose() * (Lv * Lv.transpose()).inverse();
  return -lambda * Lv_pinv * (s - s_star) + lambda_d * (d - d_star) * n.normalized();
}

// ------------------------------------------------------------------------------------------------
IbvsLaw::IbvsLaw(const IbvsParams& params, const ControllerParams& controller_params)
    : params_(params), cp_(controller_params), gravity_(model::kGravity) {
  params::validate(params_, "ibvs params");  // the experiment builds them in code
  cp_.camera_mount.q_bc.normalize();
}

IbvsLaw::Output IbvsLaw::command(const Vec3& v_w, const Quat& q_wb_in, const Quat& q_cl, double d,
                                 const HorizonReference& ref, int k) const {
  Output o;
  const Quat q_wb = q_wb_in.normalized();
  const Quat& q_bc = cp_.camera_mount.q_bc;
  const Vec3 n_c = model::bearingOf(q_cl.normalized());
  const Vec3 n_w = q_wb * (q_bc * n_c);
  Vec3 n_v = q_bc.conjugate() * n_w;  // virtual camera: R_wv = R(q_bc)
  // The law needs the point in front of the virtual camera; keep it defined (n_z ≥ 0.1) beyond.
  if (n_v.z() < 0.1) n_v = Vec3(n_v.x(), n_v.y(), 0.1).normalized();
  o.s_v = model::homogeneous(n_v);
  o.d = d;
  o.s_star = ref.s_star[static_cast<std::size_t>(k)];
  o.d_star = ref.d_star[static_cast<std::size_t>(k)];
  const double Z = d * n_v.z();
  const Vec3 v_v = ibvsTranslationalVelocity(o.s_v, o.s_star, Z, n_v, d, o.d_star,
                                             params_.lambda_per_s, params_.lambda_d_per_s);
  Vec3 v_fb = q_bc * v_v;
  if (v_fb.norm() > params_.max_feedback_speed_mps)
    v_fb *= params_.max_feedback_speed_mps / v_fb.norm();
  Vec3 v_ff = Vec3::Zero(), a_ff = Vec3::Zero();
  double yaw_rate_ff = 0.0;
  const Vec3 g_w(0.0, 0.0, -gravity_);
  if (params_.feedforward) {
    const auto ks = static_cast<std::size_t>(k);
    v_ff = ref.v_star[ks];
    const Quat& q_star = ref.q_star[ks];
    a_ff = q_star * Vec3(0.0, 0.0, ref.u_star[ks][0]) + g_w;
    yaw_rate_ff = (q_star * ref.u_star[ks].segment<3>(1)).z();
  }
  o.v_cmd_w = v_fb + v_ff;
  Vec3 a_fb = params_.k_v_per_s * (o.v_cmd_w - v_w);
  const double a_h = std::hypot(a_fb.x(), a_fb.y());
  if (a_h > params_.max_accel_m_s2) {
    a_fb.x() *= params_.max_accel_m_s2 / a_h;
    a_fb.y() *= params_.max_accel_m_s2 / a_h;
  }
  a_fb.z() =
      std::clamp(a_fb.z(), -params_.max_vertical_accel_m_s2, params_.max_vertical_accel_m_s2);
  o.a_cmd_w = a_fb + a_ff;
  // Heading: face the landmark (horizontal direction of the estimated bearing).
  o.yaw_cmd_rad =
      std::hypot(n_w.x(), n_w.y()) > 1e-3 ? std::atan2(n_w.y(), n_w.x()) : model::yawOf(q_wb);
  const Quat q_des =
      ReferenceGenerator::attitudeFromAcceleration(o.a_cmd_w, o.yaw_cmd_rad, gravity_);
  const Vec3 f_w = o.a_cmd_w - g_w;
  const Vec3 z_b = q_wb * Vec3::UnitZ();
  const auto& b = cp_.ocp;
  const double c = std::clamp(f_w.dot(z_b), b.thrust_min_m_s2, b.collectiveMax());
  const Vec3 e = model::quatErrorVector(q_des, q_wb);  // body → desired, in B (small angles)
  Vec3 omega(params_.k_att_per_s * e.x(), params_.k_att_per_s * e.y(), params_.k_yaw_per_s * e.z());
  omega += q_wb.conjugate() * Vec3(0.0, 0.0, yaw_rate_ff);
  for (int i = 0; i < 3; ++i)
    omega[i] = std::clamp(omega[i], -b.omega_max_rad_s[i], b.omega_max_rad_s[i]);
  o.u = model::packInput(c, omega);
  return o;
}

}  // namespace pcvpc::controller
