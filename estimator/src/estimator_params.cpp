#include "pcvpc/estimator/estimator_params.hpp"

#include "pcvpc/params/params.hpp"

namespace pcvpc::estimator {

void EstimatorParams::load(params::ParamReader& r) {
  r.read("publish_rate_hz", publish_rate_hz, 1.0, 1000.0);
  r.read("publish_on_tag", publish_on_tag);

  r.read("gyro_noise_rad_s_sqrt_hz", gyro_noise_rad_s_sqrt_hz, 1e-7, 1.0);
  r.read("gyro_bias_rw_rad_s2_sqrt_hz", gyro_bias_rw_rad_s2_sqrt_hz, 0.0, 1.0);
  r.read("accel_noise_m_s2_sqrt_hz", accel_noise_m_s2_sqrt_hz, 1e-6, 10.0);
  r.read("accel_bias_rw_m_s3_sqrt_hz", accel_bias_rw_m_s3_sqrt_hz, 0.0, 10.0);
  r.read("gyro_max_rad_s", gyro_max_rad_s, 1.0, 1000.0);
  r.read("accel_max_m_s2", accel_max_m_s2, 10.0, 10000.0);

  r.read("velocity_sigma_m_s", velocity_sigma_m_s, 1e-4, 10.0);
  r.read("heading_sigma_rad", heading_sigma_rad, 1e-5, 3.0);
  r.read("tag_bearing_sigma_rad", tag_bearing_sigma_rad, 1e-6, 1.0);
  r.read("tag_distance_sigma_rel", tag_distance_sigma_rel, 1e-5, 1.0);
  r.read("tag_distance_sigma_min_m", tag_distance_sigma_min_m, 1e-6, 10.0);
  r.read("feature_bearing_rw_rad_sqrt_s", feature_bearing_rw_rad_sqrt_s, 0.0, 1.0);
  r.read("feature_distance_rw_rel_sqrt_s", feature_distance_rw_rel_sqrt_s, 0.0, 1.0);
  r.read("tag_corrects_navigation", tag_corrects_navigation);

  r.read("init_accel_samples", init_accel_samples, 1, 10000);
  r.read("init_sigma_v_m_s", init_sigma_v_m_s, 1e-4, 100.0);
  r.read("init_sigma_roll_pitch_rad", init_sigma_roll_pitch_rad, 1e-5, 3.2);
  r.read("init_sigma_yaw_rad", init_sigma_yaw_rad, 1e-5, 3.2);
  r.read("init_sigma_gyro_bias_rad_s", init_sigma_gyro_bias_rad_s, 1e-7, 1.0);
  r.read("init_sigma_accel_bias_m_s2", init_sigma_accel_bias_m_s2, 1e-6, 10.0);

  r.read("gate_chi2_velocity", gate_chi2_velocity, 0.1, 1e9);
  r.read("gate_chi2_heading", gate_chi2_heading, 0.1, 1e9);
  r.read("gate_chi2_tag", gate_chi2_tag, 0.1, 1e9);
  r.read("gate_max_consecutive_rejections", gate_max_consecutive_rejections, 1, 1000000);
  r.read("tag_max_consecutive_outliers", tag_max_consecutive_outliers, 1, 1000000);

  r.read("feature_lost_age_s", feature_lost_age_s, 0.01, 100.0);
  r.read("feature_max_sigma_rad", feature_max_sigma_rad, 1e-3, 3.2);
  r.read("min_distance_m", min_distance_m, 1e-3, 100.0);

  r.read("imu_stall_timeout_s", imu_stall_timeout_s, 1e-3, 100.0);
  r.read("velocity_stall_timeout_s", velocity_stall_timeout_s, 1e-3, 100.0);
  r.read("heading_stall_timeout_s", heading_stall_timeout_s, 1e-3, 100.0);
  r.read("tag_stall_timeout_s", tag_stall_timeout_s, 1e-3, 100.0);
  r.read("imu_max_gap_s", imu_max_gap_s, 1e-3, 100.0);
  r.read("history_length_s", history_length_s, 0.0, 10.0);
  r.read("max_propagation_step_s", max_propagation_step_s, 1e-4, 0.1);

  r.section("camera_mount", [this](params::ParamReader& c) { camera_mount.load(c); });
}

}  // namespace pcvpc::estimator
