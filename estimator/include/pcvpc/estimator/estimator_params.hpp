#pragma once
/// @file
/// Parameters of the velocity-attitude-feature estimator (config/estimator.yaml). YAML keys equal
/// the field names; every field is read with its allowed range. Defaults match the simulator's
/// ADIS16448-like IMU and sensor noise of DESIGN §6.

#include <cstdint>

#include "pcvpc/model/camera.hpp"

namespace pcvpc::params {
class ParamReader;
}

namespace pcvpc::estimator {

struct EstimatorParams {
  // --- Output ---------------------------------------------------------------------------------
  double publish_rate_hz = 100.0;  ///< STATE_ESTIMATE rate of the node [Hz]
  /// Also publish an estimate right after each fused TAG detection (event-driven, low latency).
  bool publish_on_tag = true;

  // --- IMU noise (continuous-time densities) ---------------------------------------------------
  double gyro_noise_rad_s_sqrt_hz = 3.39e-4;    ///< gyro white noise [rad/s/√Hz]
  double gyro_bias_rw_rad_s2_sqrt_hz = 3.9e-5;  ///< gyro bias random walk [rad/s²/√Hz]
  double accel_noise_m_s2_sqrt_hz = 4.0e-3;     ///< accelerometer white noise [m/s²/√Hz]
  double accel_bias_rw_m_s3_sqrt_hz = 6.0e-3;   ///< accelerometer bias random walk [m/s³/√Hz]
  double gyro_max_rad_s = 35.0;   ///< |gyro| above this is rejected as invalid [rad/s]
  double accel_max_m_s2 = 160.0;  ///< |accel| above this is rejected as invalid [m/s²]

  // --- Aiding measurements -----------------------------------------------------------------------
  double velocity_sigma_m_s = 0.05;         ///< used when a VELOCITY message has sigma == 0 [m/s]
  double heading_sigma_rad = 0.01745;       ///< used when a HEADING message has sigma == 0 [rad]
  double tag_bearing_sigma_rad = 0.0026;    ///< bearing noise of a TAG detection, per axis [rad]
  double tag_distance_sigma_rel = 0.015;    ///< distance noise of a TAG detection, relative [-]
  double tag_distance_sigma_min_m = 0.005;  ///< floor of the distance noise [m]
  /// Feature process noise (unmodelled landmark / model error): bearing random walk [rad/√s].
  double feature_bearing_rw_rad_sqrt_s = 0.002;
  /// Feature process noise: distance random walk, relative to the distance [1/√s].
  double feature_distance_rw_rel_sqrt_s = 0.005;
  /// When true, TAG detections correct the navigation states through the joint covariance
  /// (robocentric single-landmark VIO); when false they only correct the feature (Schmidt update,
  /// the cross-covariance is still kept consistent).
  bool tag_corrects_navigation = true;

  // --- Initialisation ---------------------------------------------------------------------------
  int init_accel_samples = 20;               ///< IMU samples averaged for roll/pitch at start [-]
  double init_sigma_v_m_s = 0.1;             ///< initial 1σ velocity [m/s]
  double init_sigma_roll_pitch_rad = 0.1;    ///< initial 1σ roll/pitch [rad]
  double init_sigma_yaw_rad = 0.05;          ///< initial 1σ yaw [rad]
  double init_sigma_gyro_bias_rad_s = 0.01;  ///< initial 1σ gyro bias [rad/s]
  double init_sigma_accel_bias_m_s2 = 0.2;   ///< initial 1σ accelerometer bias [m/s²]

  // --- Gating -----------------------------------------------------------------------------------
  double gate_chi2_velocity = 16.27;  ///< Mahalanobis² threshold, 3 DoF (99.9 %) [-]
  double gate_chi2_heading = 10.83;   ///< Mahalanobis² threshold, 1 DoF (99.9 %) [-]
  double gate_chi2_tag = 16.27;       ///< Mahalanobis² threshold, 3 DoF (99.9 %) [-]
  /// After this many consecutive gated VELOCITY (or HEADING) messages the next one is fused
  /// ungated: a filter that has drifted away must be able to come back.
  int gate_max_consecutive_rejections = 10;
  /// After this many consecutive gated TAG detections the feature is re-initialised from the next.
  int tag_max_consecutive_outliers = 5;

  // --- Feature bookkeeping ----------------------------------------------------------------------
  double feature_lost_age_s =
      1.0;  ///< feature declared lost this long after the last fused image [s]
  double feature_max_sigma_rad = 0.5;  ///< feature dropped when its bearing 1σ exceeds this [rad]
  double min_distance_m = 0.1;         ///< feature dropped when the distance falls below this [m]

  // --- Timing -----------------------------------------------------------------------------------
  double imu_stall_timeout_s = 0.05;      ///< FLAG_IMU_STALE after this long without IMU [s]
  double velocity_stall_timeout_s = 0.2;  ///< FLAG_VELOCITY_STALE [s]
  double heading_stall_timeout_s = 0.2;   ///< FLAG_HEADING_STALE [s]
  double tag_stall_timeout_s = 0.3;       ///< FLAG_TAG_STALE (no TAG message at all) [s]
  double imu_max_gap_s =
      1.0;  ///< an IMU gap longer than this resets the filter (re-initialises) [s]
  double history_length_s = 0.5;         ///< how far back delayed measurements can be fused [s]
  double max_propagation_step_s = 0.01;  ///< longer IMU intervals are sub-stepped [s]

  model::CameraMount camera_mount;  ///< camera pose on the body (section `camera_mount`)

  void load(params::ParamReader& r);
};

}  // namespace pcvpc::estimator
