#include "pcvpc/estimator/error_state_filter.hpp"

#include <cmath>

#include "pcvpc/model/bearing.hpp"

namespace pcvpc::estimator {
namespace {

using model::skew;
using Mat32 = Eigen::Matrix<double, 3, 2>;

double wrapPi(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a <= 0.0) a += 2.0 * M_PI;
  return a - M_PI;
}

/// T = [−e2, e1]: δn = T δβ for the left tangent perturbation q = Exp(N δβ) ⊗ q̂.
Mat32 tangentToBearing(const Quat& q_cl) {
  const Eigen::Matrix<double, 3, 2> N = model::tangentBasisOf(q_cl);
  Mat32 T;
  T.col(0) = -N.col(1);
  T.col(1) = N.col(0);
  return T;
}

/// Removes the feature: nominal flag off, feature block decoupled and set to identity.
void dropFeature(FilterState& s) {
  s.x.has_feature = false;
  s.P.block<3, kNe>(kEbeta, 0).setZero();
  s.P.block<kNe, 3>(0, kEbeta).setZero();
  s.P.block<3, 3>(kEbeta, kEbeta).setIdentity();
  s.tag_outlier_run = 0;
}

}  // namespace

ErrorStateFilter::ErrorStateFilter(const EstimatorParams& params)
    : params_(params), model_(params.camera_mount) {
  const double g = params_.gyro_noise_rad_s_sqrt_hz;
  const double a = params_.accel_noise_m_s2_sqrt_hz;
  const double bg = params_.gyro_bias_rw_rad_s2_sqrt_hz;
  const double ba = params_.accel_bias_rw_m_s3_sqrt_hz;
  noise_psd_ << g * g, g * g, g * g, a * a, a * a, a * a, bg * bg, bg * bg, bg * bg, ba * ba,
      ba * ba, ba * ba;
}

ErrorCovariance ErrorStateFilter::initialCovariance() const {
  ErrorCovariance P = ErrorCovariance::Zero();
  const double sv = params_.init_sigma_v_m_s;
  const double srp = params_.init_sigma_roll_pitch_rad;
  const double sy = params_.init_sigma_yaw_rad;
  const double sbg = params_.init_sigma_gyro_bias_rad_s;
  const double sba = params_.init_sigma_accel_bias_m_s2;
  P.block<3, 3>(kEv, kEv) = sv * sv * Mat3::Identity();
  // World-frame small angles: equal roll/pitch sigmas make the horizontal block isotropic, so the
  // mapping from (roll, pitch) to world x/y does not depend on the yaw.
  P.block<3, 3>(kEtheta, kEtheta) = Eigen::Vector3d(srp * srp, srp * srp, sy * sy).asDiagonal();
  P.block<3, 3>(kEbg, kEbg) = sbg * sbg * Mat3::Identity();
  P.block<3, 3>(kEba, kEba) = sba * sba * Mat3::Identity();
  P.block<3, 3>(kEbeta, kEbeta).setIdentity();
  return P;
}

double ErrorStateFilter::tagDistanceSigma(double distance_m) const {
  return std::max(params_.tag_distance_sigma_rel * distance_m, params_.tag_distance_sigma_min_m);
}

NominalState ErrorStateFilter::propagateNominal(const NominalState& x, const Vec3& gyro,
                                                const Vec3& accel, double dt) const {
  NominalState n = x;
  const Vec3 omega = gyro - x.gyro_bias;
  const Vec3 a_b = accel - x.accel_bias;
  if (x.has_feature) {
    // Image dynamics of DESIGN §4 with the estimated velocity, attitude and bias-corrected rate.
    // The model's thrust input carries the body-z specific force; the lateral part only changes
    // v_w inside the RK4 stages by O(|a_xy| dt), negligible for the feature over one IMU interval.
    const model::State xs = model::packState(x.v_w, x.q_wb, x.q_cl, x.d);
    const model::State xn = model_.step(xs, model::packInput(a_b.z(), omega), dt);
    n.q_cl = model::fromWxyz(model::Vec4(xn.segment<4>(model::kIdxQcl)));
    n.d = xn[model::kIdxD];
  }
  if (x.has_orientation) {
    // Ṙ_ct = −[ω_c]× R_ct (header): exact for the rate held over the step.
    const Vec3 omega_c = model_.mount().q_bc.conjugate() * omega;
    n.q_ct = (model::quatExp(-dt * omega_c) * x.q_ct).normalized();
  }
  const Quat q_mid = x.q_wb * model::quatExp(0.5 * dt * omega);
  n.v_w = x.v_w + dt * (q_mid * a_b + Vec3(0.0, 0.0, -model::kGravity));
  n.q_wb = (x.q_wb * model::quatExp(dt * omega)).normalized();
  return n;
}

void ErrorStateFilter::errorDynamics(const NominalState& x, const Vec3& gyro, const Vec3& accel,
                                     ErrorCovariance* F_out, NoiseJacobian* G_out) const {
  ErrorCovariance& F = *F_out;
  NoiseJacobian& G = *G_out;
  F.setZero();
  G.setZero();
  const Mat3 R = x.q_wb.toRotationMatrix();
  const Vec3 omega = gyro - x.gyro_bias;
  const Vec3 a_b = accel - x.accel_bias;

  // δv̇ = −[R â]× δθ − R δb_a − R n_a;  δθ̇ = −R δb_g − R n_g.
  F.block<3, 3>(kEv, kEtheta) = -skew(R * a_b);
  F.block<3, 3>(kEv, kEba) = -R;
  F.block<3, 3>(kEtheta, kEbg) = -R;
  G.block<3, 3>(kEtheta, 0) = -R;
  G.block<3, 3>(kEv, 3) = -R;
  G.block<3, 3>(kEbg, 6).setIdentity();
  G.block<3, 3>(kEba, 9).setIdentity();
  if (!x.has_feature) return;

  // Feature: ṅ = −ω_c × n − (I − n nᵀ) v_c / d,  ḋ = −nᵀ v_c   (DESIGN §4 derivation),
  // v_c = R_cb (R_wbᵀ v_w + ω × p_cb_b),  ω_c = R_cb ω,  ω = ω_m − b_g − n_g.
  const model::CameraMount& mount = model_.mount();
  const Mat3 R_cb = mount.q_bc.conjugate().toRotationMatrix();
  const Vec3& p = mount.p_cb_b;
  const Mat3 Rt = R.transpose();
  const Vec3 v_c = R_cb * (Rt * x.v_w + omega.cross(p));
  const Vec3 omega_c = R_cb * omega;
  const Vec3 n = model::bearingOf(x.q_cl);
  const Mat32 T = tangentToBearing(x.q_cl);
  const Eigen::Matrix<double, 2, 3> Tt = T.transpose();
  const double d = x.d;
  const Vec3 w = -omega_c - n.cross(v_c) / d;
  const Vec3 w_perp = w - n.dot(w) * n;
  const Mat3 P_perp = Mat3::Identity() - n * n.transpose();

  const Mat3 J_n = -skew(omega_c) + (n.dot(v_c) * Mat3::Identity() + n * v_c.transpose()) / d;
  const Vec3 J_d = P_perp * v_c / (d * d);
  const Mat3 J_vc = -P_perp / d;
  const Mat3 J_wc = skew(n);

  // ∂v_c and ∂ω_c with respect to δv, δθ (world-frame), δb_g.
  const Mat3 Dvc_v = R_cb * Rt;
  const Mat3 Dvc_th = R_cb * Rt * skew(x.v_w);
  const Mat3 Dvc_bg = R_cb * skew(p);
  const Mat3 Dwc_bg = -R_cb;

  // δβ = Tᵀ δn in the basis that moves with the nominal: δβ̇ = Tᵀ (δṅ − ŵ⊥ × δn).
  F.block<2, 2>(kEbeta, kEbeta) = Tt * (J_n - skew(w_perp)) * T;
  F.block<2, 1>(kEbeta, kEd) = Tt * J_d;
  F.block<2, 3>(kEbeta, kEv) = Tt * J_vc * Dvc_v;
  F.block<2, 3>(kEbeta, kEtheta) = Tt * J_vc * Dvc_th;
  F.block<2, 3>(kEbeta, kEbg) = Tt * (J_vc * Dvc_bg + J_wc * Dwc_bg);
  F.block<1, 2>(kEd, kEbeta) = -v_c.transpose() * T;
  F.block<1, 3>(kEd, kEv) = -n.transpose() * Dvc_v;
  F.block<1, 3>(kEd, kEtheta) = -n.transpose() * Dvc_th;
  F.block<1, 3>(kEd, kEbg) = -n.transpose() * Dvc_bg;
  // Gyro white noise enters exactly like a gyro bias error.
  G.block<3, 3>(kEbeta, 0) = F.block<3, 3>(kEbeta, kEbg);
}

void ErrorStateFilter::propagate(FilterState& s, const Vec3& gyro, const Vec3& accel,
                                 double dt) const {
  ErrorCovariance F;
  NoiseJacobian G;
  errorDynamics(s.x, gyro, accel, &F, &G);
  s.x = propagateNominal(s.x, gyro, accel, dt);

  const ErrorCovariance Fdt = F * dt;
  ErrorCovariance Phi = Fdt;
  Phi.noalias() += 0.5 * Fdt * Fdt;
  Phi.diagonal().array() += 1.0;
  ErrorCovariance Q;
  Q.noalias() = G * noise_psd_.asDiagonal() * G.transpose();
  Q *= dt;
  if (s.x.has_feature) {
    const double sb = params_.feature_bearing_rw_rad_sqrt_s;
    const double sd = params_.feature_distance_rw_rel_sqrt_s * s.x.d;
    Q(kEbeta, kEbeta) += sb * sb * dt;
    Q(kEbeta + 1, kEbeta + 1) += sb * sb * dt;
    Q(kEd, kEd) += sd * sd * dt;
  }
  ErrorCovariance PPhiT;
  PPhiT.noalias() = s.P * Phi.transpose();
  s.P.noalias() = Phi * PPhiT;
  s.P += Q;
  s.P = 0.5 * (s.P + s.P.transpose()).eval();
  s.omega_b = gyro - s.x.gyro_bias;

  if (s.x.has_orientation) {
    // δφ̇ = −[ω̂_c]× δφ + R_cb n_g (+ the random walk): Φ = Exp(−ω̂_c dt), the transition of the
    // rotation itself. ω̂ from the state before the step, as the nominal propagation used.
    const Mat3 R_cb = model_.mount().q_bc.conjugate().toRotationMatrix();
    const Vec3 omega_c = R_cb * (gyro - s.x.gyro_bias);
    const Mat3 Phi_ct = model::quatExp(-dt * omega_c).toRotationMatrix();
    const double sg = params_.gyro_noise_rad_s_sqrt_hz;
    const double so = params_.feature_orientation_rw_rad_sqrt_s;
    s.P_ct = Phi_ct * s.P_ct * Phi_ct.transpose() + (sg * sg + so * so) * dt * Mat3::Identity();
    s.P_ct = 0.5 * (s.P_ct + s.P_ct.transpose()).eval();
  }

  if (s.x.has_feature) {
    const Eigen::Matrix2d Pbb = s.P.block<2, 2>(kEbeta, kEbeta);
    const double tr = Pbb.trace();
    const double det = Pbb.determinant();
    const double lmax = 0.5 * tr + std::sqrt(std::max(0.25 * tr * tr - det, 0.0));
    const double smax = params_.feature_max_sigma_rad;
    if (!std::isfinite(s.x.d) || s.x.d < params_.min_distance_m || !(lmax <= smax * smax) ||
        !std::isfinite(s.x.q_cl.w())) {
      dropFeature(s);
    }
  }
}

Eigen::Matrix<double, 3, kNe> ErrorStateFilter::velocityJacobian(const NominalState& x) const {
  // h = R_wbᵀ v_w; with R = (I + [δθ]×) R̂: δh = R̂ᵀ δv + R̂ᵀ [v̂]× δθ.
  Eigen::Matrix<double, 3, kNe> H = Eigen::Matrix<double, 3, kNe>::Zero();
  const Mat3 Rt = x.q_wb.toRotationMatrix().transpose();
  H.block<3, 3>(0, kEv) = Rt;
  H.block<3, 3>(0, kEtheta) = Rt * skew(x.v_w);
  return H;
}

Eigen::Matrix<double, 1, kNe> ErrorStateFilter::headingJacobian(const NominalState& x) const {
  // ψ = atan2(R10, R00) of R = (I + [δθ]×) R̂.
  Eigen::Matrix<double, 1, kNe> H = Eigen::Matrix<double, 1, kNe>::Zero();
  const Mat3 R = x.q_wb.toRotationMatrix();
  const double den = std::max(R(0, 0) * R(0, 0) + R(1, 0) * R(1, 0), 1e-9);
  H(0, kEtheta + 0) = -R(0, 0) * R(2, 0) / den;
  H(0, kEtheta + 1) = -R(1, 0) * R(2, 0) / den;
  H(0, kEtheta + 2) = 1.0;
  return H;
}

template <int M>
UpdateResult ErrorStateFilter::update(FilterState& s, const Eigen::Matrix<double, M, kNe>& H,
                                      const Eigen::Matrix<double, M, 1>& r,
                                      const Eigen::Matrix<double, M, M>& R, double gate_chi2,
                                      bool correct_navigation) const {
  UpdateResult res;
  const Eigen::Matrix<double, kNe, M> PHt = s.P * H.transpose();
  const Eigen::Matrix<double, M, M> S = H * PHt + R;
  const Eigen::Matrix<double, M, M> S_inv = S.inverse();
  res.mahalanobis2 = r.dot(S_inv * r);
  if (!std::isfinite(res.mahalanobis2)) {
    res.outcome = UpdateOutcome::kInvalid;
    return res;
  }
  if (gate_chi2 > 0.0 && res.mahalanobis2 > gate_chi2) {
    res.outcome = UpdateOutcome::kGated;
    return res;
  }
  Eigen::Matrix<double, kNe, M> K = PHt * S_inv;
  if (!correct_navigation) K.template topRows<kNavDim>().setZero();
  if (!s.x.has_feature) K.template bottomRows<3>().setZero();
  // Joseph form: valid for any gain (including the Schmidt gain above), keeps P symmetric PD.
  ErrorCovariance IKH = -K * H;
  IKH.diagonal().array() += 1.0;
  const ErrorCovariance P_old = s.P;
  ErrorCovariance tmp;
  tmp.noalias() = P_old * IKH.transpose();
  s.P.noalias() = IKH * tmp;
  s.P.noalias() += K * R * K.transpose();
  s.P = 0.5 * (s.P + s.P.transpose()).eval();
  inject(s, K * r);
  res.outcome = UpdateOutcome::kFused;
  return res;
}

void ErrorStateFilter::inject(FilterState& s, const ErrorVector& dx) const {
  s.x = boxPlus(s.x, dx);
  // Reset Jacobian of the world-frame attitude error: δθ⁺ ≈ (I + ½[δθ̂]×)(δθ − δθ̂).
  const Mat3 Gth = Mat3::Identity() + 0.5 * skew(dx.segment<3>(kEtheta));
  const Eigen::Matrix<double, 3, kNe> rows = Gth * s.P.block<3, kNe>(kEtheta, 0);
  s.P.block<3, kNe>(kEtheta, 0) = rows;
  const Eigen::Matrix<double, kNe, 3> cols = s.P.block<kNe, 3>(0, kEtheta) * Gth.transpose();
  s.P.block<kNe, 3>(0, kEtheta) = cols;
  s.P = 0.5 * (s.P + s.P.transpose()).eval();
  if (s.x.has_feature && s.x.d < params_.min_distance_m) dropFeature(s);
}

NominalState ErrorStateFilter::boxPlus(const NominalState& x, const ErrorVector& dx) {
  NominalState n = x;
  n.v_w += dx.segment<3>(kEv);
  n.q_wb = (model::quatExp(dx.segment<3>(kEtheta)) * x.q_wb).normalized();
  n.gyro_bias += dx.segment<3>(kEbg);
  n.accel_bias += dx.segment<3>(kEba);
  if (x.has_feature) {
    const Vec3 theta = model::tangentBasisOf(x.q_cl) * dx.segment<2>(kEbeta);
    n.q_cl = (model::quatExp(theta) * x.q_cl).normalized();
    n.d += dx[kEd];
  }
  return n;
}

ErrorVector ErrorStateFilter::boxMinus(const NominalState& x_true, const NominalState& x_hat) {
  ErrorVector dx = ErrorVector::Zero();
  dx.segment<3>(kEv) = x_true.v_w - x_hat.v_w;
  dx.segment<3>(kEtheta) = model::quatLog(x_true.q_wb * x_hat.q_wb.conjugate());
  dx.segment<3>(kEbg) = x_true.gyro_bias - x_hat.gyro_bias;
  dx.segment<3>(kEba) = x_true.accel_bias - x_hat.accel_bias;
  if (x_true.has_feature && x_hat.has_feature) {
    // Bearing-only definition: the rotation about n̂ is a gauge freedom of q_cl.
    const Vec3 theta =
        model::angleAxisBetween(model::bearingOf(x_true.q_cl), model::bearingOf(x_hat.q_cl));
    dx.segment<2>(kEbeta) = model::tangentBasisOf(x_hat.q_cl).transpose() * theta;
    dx[kEd] = x_true.d - x_hat.d;
  }
  return dx;
}

UpdateResult ErrorStateFilter::updateVelocity(FilterState& s, const Vec3& v_body, double sigma_m_s,
                                              bool gate) const {
  const Eigen::Matrix<double, 3, kNe> H = velocityJacobian(s.x);
  const Vec3 r = v_body - s.x.q_wb.conjugate() * s.x.v_w;
  const Mat3 R = sigma_m_s * sigma_m_s * Mat3::Identity();
  return update<3>(s, H, r, R, gate ? params_.gate_chi2_velocity : 0.0, true);
}

UpdateResult ErrorStateFilter::updateHeading(FilterState& s, double yaw_rad, double sigma_rad,
                                             bool gate) const {
  const Eigen::Matrix<double, 1, kNe> H = headingJacobian(s.x);
  Eigen::Matrix<double, 1, 1> r;
  r(0) = wrapPi(yaw_rad - model::yawOf(s.x.q_wb));
  Eigen::Matrix<double, 1, 1> R;
  R(0) = sigma_rad * sigma_rad;
  return update<1>(s, H, r, R, gate ? params_.gate_chi2_heading : 0.0, true);
}

UpdateResult ErrorStateFilter::updateTag(FilterState& s, const Quat& q_cl_meas, double distance_m,
                                         bool gate) const {
  if (!s.x.has_feature) return UpdateResult{};
  const Vec3 n_hat = model::bearingOf(s.x.q_cl);
  const Vec3 n_meas = model::bearingOf(q_cl_meas.normalized());
  const Vec3 theta = model::angleAxisBetween(n_meas, n_hat);  // rotation taking n̂ onto n_meas
  Eigen::Matrix<double, 3, 1> r;
  r.head<2>() = model::tangentBasisOf(s.x.q_cl).transpose() * theta;
  r(2) = distance_m - s.x.d;
  Eigen::Matrix<double, 3, kNe> H = Eigen::Matrix<double, 3, kNe>::Zero();
  H(0, kEbeta) = 1.0;
  H(1, kEbeta + 1) = 1.0;
  H(2, kEd) = 1.0;
  const double sb = tagBearingSigma();
  const double sd = tagDistanceSigma(distance_m);
  const Eigen::Vector3d R_diag(sb * sb, sb * sb, sd * sd);
  const Mat3 R = R_diag.asDiagonal();
  return update<3>(s, H, r, R, gate ? params_.gate_chi2_tag : 0.0, params_.tag_corrects_navigation);
}

void ErrorStateFilter::initialiseFeature(FilterState& s, const Quat& q_cl_meas,
                                         double distance_m) const {
  s.x.q_cl = q_cl_meas.normalized();
  s.x.d = distance_m;
  s.x.has_feature = true;
  s.P.block<3, kNe>(kEbeta, 0).setZero();
  s.P.block<kNe, 3>(0, kEbeta).setZero();
  const double sb = tagBearingSigma();
  const double sd = tagDistanceSigma(distance_m);
  s.P(kEbeta, kEbeta) = sb * sb;
  s.P(kEbeta + 1, kEbeta + 1) = sb * sb;
  s.P(kEd, kEd) = sd * sd;
  s.tag_outlier_run = 0;
}

Mat3 ErrorStateFilter::orientationNoise(const Quat& q_ct, double distance_m) const {
  const double d = std::max(distance_m, params_.min_distance_m);
  const double s = params_.tag_size_m;
  const double sa = params_.tag_corner_sigma_rad;
  const double s_tilt = 2.0 * sa * d * d / (s * s);
  const double s_roll = sa * d / (std::sqrt(2.0) * s);
  const Mat3 R_ct = q_ct.normalized().toRotationMatrix();
  const Vec3 var_t(s_tilt * s_tilt, s_tilt * s_tilt, s_roll * s_roll);
  return R_ct * var_t.asDiagonal() * R_ct.transpose();
}

Eigen::Vector4d ErrorStateFilter::orientationRate(const Quat& q_ct, const Vec3& omega_b) const {
  // q̇_ct = ½ (0, −ω_c) ⊗ q_ct, ω_c = R_cb ω_b.
  const Vec3 omega_c = model_.mount().q_bc.conjugate() * omega_b;
  const Quat w(0.0, -omega_c.x(), -omega_c.y(), -omega_c.z());
  const Quat qd = w * q_ct;
  return 0.5 * Eigen::Vector4d(qd.w(), qd.x(), qd.y(), qd.z());
}

UpdateResult ErrorStateFilter::updateOrientation(FilterState& s, const Quat& q_ct_meas,
                                                 double distance_m, bool gate) const {
  UpdateResult res;
  if (!s.x.has_orientation) return res;
  const Quat q_meas = q_ct_meas.normalized();
  const Vec3 r = model::quatLog(q_meas * s.x.q_ct.conjugate());  // sign-safe (shortest rotation)
  const Mat3 R = orientationNoise(q_meas, distance_m);
  const Mat3 S = s.P_ct + R;
  const Mat3 S_inv = S.inverse();
  res.mahalanobis2 = r.dot(S_inv * r);
  if (!std::isfinite(res.mahalanobis2)) return res;
  if (gate && res.mahalanobis2 > params_.gate_chi2_tag_orientation) {
    res.outcome = UpdateOutcome::kGated;
    return res;
  }
  // H = I: K = P S⁻¹; Joseph form.
  const Mat3 K = s.P_ct * S_inv;
  const Mat3 IK = Mat3::Identity() - K;
  s.P_ct = IK * s.P_ct * IK.transpose() + K * R * K.transpose();
  s.P_ct = 0.5 * (s.P_ct + s.P_ct.transpose()).eval();
  s.x.q_ct = (model::quatExp(K * r) * s.x.q_ct).normalized();
  res.outcome = UpdateOutcome::kFused;
  return res;
}

void ErrorStateFilter::initialiseOrientation(FilterState& s, const Quat& q_ct_meas,
                                             double distance_m) const {
  s.x.q_ct = q_ct_meas.normalized();
  s.x.has_orientation = true;
  s.P_ct = orientationNoise(s.x.q_ct, distance_m);
  s.orientation_outlier_run = 0;
}

}  // namespace pcvpc::estimator
