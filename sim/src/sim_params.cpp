#include "pcvpc/sim/sim_params.hpp"

#include "pcvpc/params/params.hpp"

namespace pcvpc::sim {

void VehicleParams::load(params::ParamReader& r) {
  r.read("mass_kg", mass_kg, 0.01, 100.0);
  r.read("inertia_kg_m2", inertia_kg_m2, 1e-6, 100.0);
  r.read("arm_length_m", arm_length_m, 0.01, 5.0);
  r.read("gravity_mps2", gravity_mps2, 0.0, 100.0);
  r.read("body_drag_n_s_m", body_drag_n_s_m, 0.0, 100.0);
  r.read("rotor_drag_n_s_m", rotor_drag_n_s_m, 0.0, 100.0);
  r.read("ground_clearance_m", ground_clearance_m, 0.0, 5.0);
  r.read("max_touchdown_speed_mps", max_touchdown_speed_mps, 0.0, 100.0);
  r.read("max_touchdown_tilt_deg", max_touchdown_tilt_deg, 0.0, 180.0);
}

void MotorParams::load(params::ParamReader& r) {
  r.read("max_thrust_n", max_thrust_n, 0.01, 1000.0);
  r.read("min_thrust_n", min_thrust_n, 0.0, 1000.0);
  if (min_thrust_n >= max_thrust_n) r.fail("min_thrust_n", "must be below max_thrust_n");
  r.read("tau_up_s", tau_up_s, 1e-4, 1.0);
  r.read("tau_down_s", tau_down_s, 1e-4, 1.0);
  r.read("torque_coeff_m", torque_coeff_m, 1e-5, 1.0);
}

void RateControlParams::load(params::ParamReader& r) {
  r.read("p_1_s", p_1_s, 0.0, 1000.0);
  r.read("i_1_s2", i_1_s2, 0.0, 10000.0);
  r.read("d", d, 0.0, 10.0);
  r.read("d_cutoff_hz", d_cutoff_hz, 0.1, 1000.0);
  r.read("i_limit_rad_s2", i_limit_rad_s2, 0.0, 1000.0);
  r.read("gyroscopic_feedforward", gyroscopic_feedforward);
}

void CommandParams::load(params::ParamReader& r) {
  r.read("timeout_s", timeout_s, 0.001, 10.0);
  r.read("thrust_min_mps2", thrust_min_mps2, 0.0, 100.0);
  r.read("thrust_max_mps2", thrust_max_mps2, 0.0, 100.0);
  if (thrust_max_mps2 <= thrust_min_mps2) r.fail("thrust_max_mps2", "must exceed thrust_min_mps2");
  r.read("rate_max_rad_s", rate_max_rad_s, 0.0, 100.0);
  r.read("failsafe_hover_s", failsafe_hover_s, 0.0, 3600.0);
  r.read("failsafe_descent_mps", failsafe_descent_mps, 0.01, 10.0);
  r.read("attitude_gain_1_s", attitude_gain_1_s, 0.0, 100.0);
  r.read("vertical_speed_gain_1_s", vertical_speed_gain_1_s, 0.0, 100.0);
}

void SensorParams::load(params::ParamReader& r) {
  r.read("noise_enabled", noise_enabled);
  r.read("imu_hz", imu_hz, 1.0, 2000.0);
  r.read("imu_latency_s", imu_latency_s, 0.0, 1.0);
  r.read("gyro_noise_density_rad_s_sqrt_hz", gyro_noise_density_rad_s_sqrt_hz, 0.0, 1.0);
  r.read("gyro_random_walk_rad_s2_sqrt_hz", gyro_random_walk_rad_s2_sqrt_hz, 0.0, 1.0);
  r.read("gyro_turn_on_bias_sigma_rad_s", gyro_turn_on_bias_sigma_rad_s, 0.0, 1.0);
  r.read("accel_noise_density_m_s2_sqrt_hz", accel_noise_density_m_s2_sqrt_hz, 0.0, 10.0);
  r.read("accel_random_walk_m_s3_sqrt_hz", accel_random_walk_m_s3_sqrt_hz, 0.0, 10.0);
  r.read("accel_turn_on_bias_sigma_m_s2", accel_turn_on_bias_sigma_m_s2, 0.0, 10.0);
  r.read("velocity_hz", velocity_hz, 1.0, 1000.0);
  r.read("velocity_latency_s", velocity_latency_s, 0.0, 1.0);
  r.read("velocity_sigma_mps", velocity_sigma_mps, 0.0, 10.0);
  r.read("heading_hz", heading_hz, 1.0, 1000.0);
  r.read("heading_latency_s", heading_latency_s, 0.0, 1.0);
  r.read("heading_sigma_deg", heading_sigma_deg, 0.0, 180.0);
  r.read("camera_hz", camera_hz, 1.0, 500.0);
  r.read("camera_latency_s", camera_latency_s, 0.0, 1.0);
  r.read("truth_hz", truth_hz, 100.0, 2000.0);
  r.read("status_hz", status_hz, 0.1, 1000.0);
}

void SimParams::load(params::ParamReader& r) {
  r.read("physics_hz", physics_hz, 500, 100000);
  if (1000000 % physics_hz != 0) {
    r.fail("physics_hz",
           "1e6 / physics_hz must be an integer number of microseconds "
           "(e.g. 500, 1000, 2000, 4000, 5000)");
  }
  r.section("vehicle", [&](params::ParamReader& c) { vehicle.load(c); });
  r.section("motors", [&](params::ParamReader& c) { motors.load(c); });
  if (4.0 * motors.max_thrust_n <= vehicle.mass_kg * vehicle.gravity_mps2) {
    r.fail("motors.max_thrust_n", "4 * max_thrust_n must exceed the weight (cannot hover)");
  }
  r.section("rate_control", [&](params::ParamReader& c) { rate_control.load(c); });
  r.section("command", [&](params::ParamReader& c) { command.load(c); });
  r.section("sensors", [&](params::ParamReader& c) { sensors.load(c); });
  r.section("camera", [&](params::ParamReader& c) { camera.load(c); });
  r.section("camera_mount", [&](params::ParamReader& c) { camera_mount.load(c); });
  r.section("render", [&](params::ParamReader& c) { render.load(c); });
}

}  // namespace pcvpc::sim
