// pcvpc_bench estimator: cost of one IMU propagation step and of one delayed TAG update (roll-back,
// update, replay of the 30–60 ms of buffered IMU and aiding measurements) on one core.
//   pcvpc_bench estimator [--seconds S]   (simulated flight length, default 30)
#include <cmath>
#include <cstring>
#include <iostream>
#include <random>
#include <vector>

#include "pcvpc/bench/bench.hpp"
#include "pcvpc/estimator/estimator.hpp"
#include "pcvpc/model/bearing.hpp"

namespace {

using pcvpc::model::Quat;
using pcvpc::model::Vec3;

/// A hovering body swaying in roll/pitch/yaw (exact kinematics are not needed for timing), seeing
/// the landmark ahead; gyro/accel with white noise.
struct Sway {
  double t;
  Quat q;
  Vec3 omega;
};
Sway swayAt(double t) {
  const double roll = 0.3 * std::sin(2.0 * t), pitch = 0.25 * std::sin(1.7 * t + 0.4),
               yaw = 0.4 * std::sin(1.3 * t);
  const double h = 1e-4;
  auto att = [](double tt) {
    return pcvpc::model::fromEulerZyx(0.3 * std::sin(2.0 * tt), 0.25 * std::sin(1.7 * tt + 0.4),
                                      0.4 * std::sin(1.3 * tt));
  };
  const Vec3 w = pcvpc::model::quatLog(att(t - h).conjugate() * att(t + h)) / (2 * h);
  return Sway{t, pcvpc::model::fromEulerZyx(roll, pitch, yaw), w};
}

}  // namespace

PCVPC_REGISTER_BENCH(estimator, "estimator: IMU propagation and delayed TAG update cost") {
  double seconds = 30.0;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--seconds") == 0) seconds = std::atof(argv[i + 1]);
  }
  const bool pinned = pcvpc::bench::pinToOneCore();
  pcvpc::estimator::EstimatorParams params;
  pcvpc::estimator::VelocityAttitudeFeatureEstimator est(params);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> N(0.0, 1.0);

  const std::int64_t t0 = 1'000'000'000;
  const std::int64_t imu_dt = 5000, aid_dt = 20000, cam_dt = 33333, latency = 45000;
  pcvpc::bench::Samples imu_us, tag_us, vel_us;
  struct PendingTag {
    std::int64_t arrival_utime;  ///< when the detector's answer reaches the estimator [us]
    pcvpc::estimator::TagObservation tag;
  };
  std::vector<PendingTag> pending;
  std::int64_t next_aid = t0, next_cam = t0;
  const Vec3 landmark_b(8.0, 0.3, -0.2);  // landmark relative to the body, roughly ahead
  const Quat q_bc = params.camera_mount.q_bc;

  for (std::int64_t t = t0; t < t0 + static_cast<std::int64_t>(seconds * 1e6); t += imu_dt) {
    const Sway s = swayAt(1e-6 * static_cast<double>(t - t0));
    pcvpc::estimator::ImuSample imu;
    imu.utime = t;
    const Vec3 f = s.q.conjugate() * Vec3(0, 0, 9.81);
    for (int i = 0; i < 3; ++i) {
      imu.gyro_b[i] = s.omega[i] + 4.8e-3 * N(rng);
      imu.accel_b[i] = f[i] + 0.057 * N(rng);
    }
    pcvpc::bench::Stopwatch sw;
    est.onImu(imu);
    if (est.initialised()) imu_us.add(sw.elapsedUs());

    if (t >= next_aid) {
      next_aid += aid_dt;
      pcvpc::estimator::VelocityMeasurement v;
      v.utime = t;
      for (int i = 0; i < 3; ++i) v.v_b[i] = 0.05 * N(rng);
      v.sigma_m_s = 0.05;
      pcvpc::estimator::HeadingMeasurement h;
      h.utime = t;
      h.yaw_rad = pcvpc::model::yawOf(s.q) + 0.0175 * N(rng);
      h.sigma_rad = 0.0175;
      sw.reset();
      est.onVelocity(v);
      if (est.initialised()) vel_us.add(sw.elapsedUs());
      est.onHeading(h);
    }
    if (t >= next_cam) {
      next_cam += cam_dt;
      // Landmark fixed in a yaw-free world frame; seen from the swaying camera.
      const Vec3 p_c = q_bc.conjugate() * (s.q.conjugate() * landmark_b);
      PendingTag m;
      m.arrival_utime = t + latency;
      m.tag.utime = t;
      m.tag.detected = true;
      m.tag.distance_m = p_c.norm() * (1.0 + 0.01 * N(rng));
      m.tag.q_cl = pcvpc::model::bearingQuatFromVector(p_c);
      pending.push_back(m);
    }
    while (!pending.empty() && pending.front().arrival_utime <= t) {
      sw.reset();
      est.onTag(pending.front().tag);
      if (est.initialised()) tag_us.add(sw.elapsedUs());
      pending.erase(pending.begin());
    }
  }
  std::cout << "estimator bench: " << seconds << " s simulated, pinned=" << pinned
            << ", IMU samples " << imu_us.size() << ", tags " << tag_us.size() << " (fused "
            << est.stats().tag_fused << ", gated " << est.stats().tag_gated << ", rollbacks "
            << est.stats().rollbacks << ")\n";
  std::cout << "  imu update   p50 " << imu_us.percentile(50) << " us  p99 "
            << imu_us.percentile(99) << " us  max " << imu_us.max() << " us\n";
  std::cout << "  tag update   p50 " << tag_us.percentile(50) << " us  p99 "
            << tag_us.percentile(99)
            << " us (45 ms latency: roll-back + replay of 9 IMU intervals)\n";
  std::cout << "  velocity upd p50 " << vel_us.percentile(50) << " us  p99 "
            << vel_us.percentile(99) << " us\n";
  pcvpc::bench::JsonLine j;
  j.add("bench", std::string("estimator"))
      .add("imu_update_p50_us", imu_us.percentile(50))
      .add("imu_update_p99_us", imu_us.percentile(99))
      .add("tag_update_p50_us", tag_us.percentile(50))
      .add("tag_update_p99_us", tag_us.percentile(99))
      .add("velocity_update_p50_us", vel_us.percentile(50))
      .add("velocity_update_p99_us", vel_us.percentile(99))
      .add("tag_latency_ms", 45.0)
      .add("peak_rss_mb", pcvpc::bench::peakRssMb());
  j.print();
  return 0;
}
