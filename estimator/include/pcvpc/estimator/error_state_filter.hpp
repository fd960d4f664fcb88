#pragma once
/// @file
/// The mathematics of the estimator: one error-state EKF over the navigation states and the
/// landmark feature, with no buffering, no time bookkeeping and no messages (those live in
/// VelocityAttitudeFeatureEstimator).
///
/// Nominal state: v_w, q_wb, gyro bias b_g, accelerometer bias b_a (all in B), feature q_cl, d.
/// Error state (15), x_true = x̂ ⊞ δx:
///   δv   (0..2)   v_w = v̂_w + δv                              world frame [m/s]
///   δθ   (3..5)   q_wb = Exp(δθ) ⊗ q̂_wb                        world-frame small angle [rad]
///   δb_g (6..8)   b_g = b̂_g + δb_g                             [rad/s]
///   δb_a (9..11)  b_a = b̂_a + δb_a                             [m/s²]
///   δβ   (12..13) q_cl = Exp(N(q̂_cl) δβ) ⊗ q̂_cl, N = [q̂⊙e_x, q̂⊙e_y]   tangent bearing [rad]
///   δd   (14)     d = d̂ + δd                                   [m]
///
/// One joint covariance: the feature is propagated with the estimated velocity, attitude and
/// bias-corrected rate (DESIGN §4), so its error is correlated with theirs; keeping the cross terms
/// makes the feature's uncertainty honest after a dropout and lets a detection correct the
/// navigation states (or, with tag_corrects_navigation = false, only the feature — a Schmidt
/// update that keeps the cross-covariance consistent).
///
/// Propagation: IMU-driven, ω̂ = ω_m − b̂_g, â = a_m − b̂_a,
///   v̇_w = R_wb â + g_w,  q̇_wb = ½ q_wb ⊗ (0, ω̂)  (DESIGN §4, correction (a)),
///   q_cl, d with model::PcvpcModel::step (RK4 of the image dynamics, correction (b)).
/// Error dynamics (continuous, F = ∂δẋ/∂δx) are analytic; Φ = I + F dt + ½ (F dt)².
///
/// The landmark's orientation q_ct (tag frame L → camera C, the PnP rotation) is the third part
/// of the feature. Image dynamics: the landmark is static in W, so with R_ct = R_cb R_bw R_wt and
/// Ṙ_bw = d/dt (R_wbᵀ) = −[ω]× R_bw (ω the body rate in B, Ṙ_wb = R_wb [ω]×):
///   Ṙ_ct = R_cb (−[ω]× R_bw) R_wt = −[R_cb ω]× R_cb R_bw R_wt = −[ω_c]× R_ct,  ω_c = R_cb ω,
/// a pure rotation by the camera's angular velocity, independent of the translation (the camera
/// offset p_cb_b only moves the origin). In quaternions q̇_ct = ½ (0, −ω_c) ⊗ q_ct (ω_c in C:
/// multiplied on the LEFT), integrated exactly over a step with the rate held: q_ct ← Exp(−ω_c dt)
/// ⊗ q_ct. Error δφ (camera-frame small angle), q_ct = Exp(δφ) ⊗ q̂_ct, with ω = ω_m − b̂_g − δb_g
/// − n_g: from (I + [δφ]×) R̂ and [a]×[b]× − [b]×[a]× = [a × b]×,
///   δφ̇ = −[ω̂_c]× δφ + R_cb (δb_g + n_g).
/// The orientation is kept in its own 3×3 covariance P_ct, not in the joint one: it corrects
/// nothing else (the bearing/distance/navigation filter is unchanged by it) and its coupling to
/// the gyro-bias error is approximated by process noise (gyro white noise plus the random walk
/// feature_orientation_rw_rad_sqrt_s, which covers a bias error of ≲ 2e-3 rad/s over the 33 ms
/// between detections many times over). A detection's PnP rotation updates it with the
/// corner-noise covariance of orientationNoise().
#include <Eigen/Core>
#include <cstdint>

#include "pcvpc/estimator/estimator_params.hpp"
#include "pcvpc/model/pcvpc_model.hpp"

namespace pcvpc::estimator {

using model::Mat3;
using model::Quat;
using model::Vec3;

constexpr int kNe = 15;  ///< error-state dimension
constexpr int kEv = 0;
constexpr int kEtheta = 3;
constexpr int kEbg = 6;
constexpr int kEba = 9;
constexpr int kEbeta = 12;
constexpr int kEd = 14;
constexpr int kNavDim = 12;    ///< δv, δθ, δb_g, δb_a
constexpr int kNoiseDim = 12;  ///< n_g, n_a, n_bg, n_ba

using ErrorVector = Eigen::Matrix<double, kNe, 1>;
using ErrorCovariance = Eigen::Matrix<double, kNe, kNe>;
using NoiseJacobian = Eigen::Matrix<double, kNe, kNoiseDim>;

/// Nominal state.
struct NominalState {
  Vec3 v_w = Vec3::Zero();         ///< velocity of B in W [m/s]
  Quat q_wb = Quat::Identity();    ///< attitude B -> W
  Vec3 gyro_bias = Vec3::Zero();   ///< [rad/s]
  Vec3 accel_bias = Vec3::Zero();  ///< [m/s²]
  Quat q_cl = Quat::Identity();    ///< bearing quaternion; meaningful only when has_feature
  double d = 1.0;                  ///< distance camera -> landmark [m]; only when has_feature
  bool has_feature = false;        ///< a feature has been initialised and not dropped
  Quat q_ct = Quat::Identity();    ///< landmark orientation L -> C; only when has_orientation
  bool has_orientation = false;    ///< q_ct initialised from a detection and not dropped
};

/// Full filter state at one instant (the unit that is snapshotted for delayed updates).
struct FilterState {
  std::int64_t utime = 0;  ///< time of this state [us]
  NominalState x;
  ErrorCovariance P = ErrorCovariance::Identity();
  Vec3 omega_b = Vec3::Zero();              ///< bias-corrected rate at utime [rad/s]
  std::int64_t last_fused_image_utime = 0;  ///< image time of the last fused detection [us]
  int tag_outlier_run = 0;                  ///< consecutive gated detections
  int velocity_reject_run = 0;              ///< consecutive gated VELOCITY
  int heading_reject_run = 0;               ///< consecutive gated HEADING
  /// Covariance of δφ, q_ct = Exp(δφ) ⊗ q̂_ct (camera-frame small angle) [rad²].
  Mat3 P_ct = Mat3::Identity();
  std::int64_t last_orientation_image_utime = 0;  ///< image time of the last fused q_ct [us]
  int orientation_outlier_run = 0;                ///< consecutive gated orientations
  /// Index in EstimatorParams::target_sequence of the tag the feature is (0 without a sequence).
  int target = 0;
};

/// What a measurement update did.
enum class UpdateOutcome { kFused, kGated, kInvalid };

/// Result of an update.
struct UpdateResult {
  UpdateOutcome outcome = UpdateOutcome::kInvalid;
  double mahalanobis2 = 0.0;  ///< rᵀ S⁻¹ r [-]
};

class ErrorStateFilter {
 public:
  explicit ErrorStateFilter(const EstimatorParams& params);

  const EstimatorParams& params() const { return params_; }
  const model::PcvpcModel& model() const { return model_; }

  /// Covariance at initialisation for attitude q_wb (roll/pitch/yaw sigmas mapped to world axes),
  /// velocity and biases from the params; feature block identity, uncorrelated.
  ErrorCovariance initialCovariance() const;

  /// Propagates the state by dt [s] with the IMU held at (gyro, accel) (the caller passes the
  /// interval's mid-point sample). Covariance: P ← Φ P Φᵀ + Q_d, symmetrised.
  void propagate(FilterState& s, const Vec3& gyro, const Vec3& accel, double dt) const;

  /// Continuous error dynamics at the nominal state: F = ∂δẋ/∂δx (15×15) and
  /// G = ∂δẋ/∂n (15×12, noise order n_g, n_a, n_bg, n_ba).
  void errorDynamics(const NominalState& x, const Vec3& gyro, const Vec3& accel, ErrorCovariance* F,
                     NoiseJacobian* G) const;

  /// Nominal propagation only (no covariance), for tests and finite differences.
  NominalState propagateNominal(const NominalState& x, const Vec3& gyro, const Vec3& accel,
                                double dt) const;

  /// Body-frame velocity update, h = R_wbᵀ v_w. `gate` false fuses unconditionally.
  UpdateResult updateVelocity(FilterState& s, const Vec3& v_body, double sigma_m_s,
                              bool gate) const;
  /// Heading update, h = yaw(q_wb), innovation wrapped to (−π, π].
  UpdateResult updateHeading(FilterState& s, double yaw_rad, double sigma_rad, bool gate) const;
  /// Feature update from a detection (bearing quaternion and distance), tangent-space residual
  /// r_β = Nᵀ θ(n_meas, n̂) (the paper's θ, eq. (3)), r_d = d_meas − d̂.
  UpdateResult updateTag(FilterState& s, const Quat& q_cl_meas, double distance_m, bool gate) const;
  /// (Re-)initialises the feature from a detection: nominal set, feature block reset to the
  /// detection's noise, cross-covariance zero.
  void initialiseFeature(FilterState& s, const Quat& q_cl_meas, double distance_m) const;

  /// Orientation update from a detection's PnP rotation q_ct (tag L → camera C) at distance_m:
  /// residual r = Log(q_meas ⊗ q̂_ct⁻¹) (camera frame), H = I, R = orientationNoise().
  UpdateResult updateOrientation(FilterState& s, const Quat& q_ct_meas, double distance_m,
                                 bool gate) const;
  /// (Re-)initialises the orientation from a detection with the measurement's covariance.
  void initialiseOrientation(FilterState& s, const Quat& q_ct_meas, double distance_m) const;
  /// Covariance of the PnP rotation from the corner noise (camera-frame small angle) [rad²].
  /// First order, for a square tag of edge s (tag_size_m) at distance d seen face-on, corners with
  /// angular noise σ_a (tag_corner_sigma_rad) per image axis, least squares over the 4 corners:
  ///  - a tilt α about an in-plane tag axis moves the corners' depths by ±(s/2) α and their image
  ///    coordinates across that axis by ±s² α / (4 d²) in a keystone pattern (orthogonal to
  ///    translation, scale and in-plane rotation): σ_tilt = σ_a / (2 · s²/(4 d²)) = 2 σ_a d²/s²;
  ///  - an in-plane rotation γ moves each corner tangentially by (s/√2)/d · γ:
  ///    σ_γ = σ_a / (2 · s/(√2 d)) = σ_a d / (√2 s);
  /// diag(σ_tilt², σ_tilt², σ_γ²) in the tag frame, rotated into C: R_ct Σ_t R_ctᵀ. Face-on is the
  /// worst case for the tilt (an oblique view determines it to first order).
  Mat3 orientationNoise(const Quat& q_ct, double distance_m) const;
  /// q̇_ct of the image dynamics for the bias-corrected body rate omega_b [rad/s] (w, x, y, z).
  Eigen::Vector4d orientationRate(const Quat& q_ct, const Vec3& omega_b) const;

  /// Measurement Jacobians at the nominal state (tests compare them to finite differences).
  Eigen::Matrix<double, 3, kNe> velocityJacobian(const NominalState& x) const;
  Eigen::Matrix<double, 1, kNe> headingJacobian(const NominalState& x) const;

  /// x ⊞ δx (the error definitions above).
  static NominalState boxPlus(const NominalState& x, const ErrorVector& dx);
  /// x_true ⊟ x_hat: the error vector with x_true = x_hat ⊞ δx (first-order exact inverse).
  static ErrorVector boxMinus(const NominalState& x_true, const NominalState& x_hat);

  /// Tag measurement noise for a detection at `distance_m`: bearing and distance 1σ.
  double tagBearingSigma() const { return params_.tag_bearing_sigma_rad; }
  double tagDistanceSigma(double distance_m) const;

 private:
  template <int M>
  UpdateResult update(FilterState& s, const Eigen::Matrix<double, M, kNe>& H,
                      const Eigen::Matrix<double, M, 1>& r, const Eigen::Matrix<double, M, M>& R,
                      double gate_chi2, bool correct_navigation) const;
  /// Injects δx into the nominal state and applies the reset Jacobian to P.
  void inject(FilterState& s, const ErrorVector& dx) const;

  EstimatorParams params_;
  model::PcvpcModel model_;
  Eigen::Matrix<double, kNoiseDim, 1> noise_psd_;  ///< diagonal of Q_c
};

}  // namespace pcvpc::estimator
