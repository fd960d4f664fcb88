#pragma once
/// @file
/// Sensor error models. Every stream owns its generator, seeded from the scenario seed and a
/// stream id, so enabling or re-rating one stream never changes another's noise.
///
/// Gaussian samples come from std::mt19937_64 through Box–Muller written here (not
/// std::normal_distribution, whose algorithm is implementation-defined), so streams are identical
/// across standard libraries.

#include <cstdint>
#include <random>

#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::sim {

using model::Vec3;

/// Seed of stream `stream_id` for scenario seed `seed` (splitmix64 of both).
std::uint64_t streamSeed(std::uint64_t seed, std::uint64_t stream_id);

/// Stream ids.
enum StreamId : std::uint64_t {
  kStreamImu = 1,
  kStreamVelocity = 2,
  kStreamHeading = 3,
  kStreamCamera = 4,
  kStreamBaro = 5,
};

/// Unit normal and uniform samples from a seeded mt19937_64.
class GaussianRng {
 public:
  explicit GaussianRng(std::uint64_t seed = 0) : eng_(seed) {}
  /// N(0, 1).
  double normal();
  /// Three independent N(0, 1).
  Vec3 normal3() { return Vec3(normal(), normal(), normal()); }
  /// U[0, 1).
  double uniform() { return static_cast<double>(eng_() >> 11) * 0x1.0p-53; }
  std::uint64_t bits() { return eng_(); }

 private:
  std::mt19937_64 eng_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

/// IMU error model: white noise with density σ_c (discrete σ = σ_c √rate) plus a bias random walk
/// (b_{k+1} = b_k + σ_rw √Δt n_k) started from a turn-on bias; per axis, gyro and accelerometer.
class ImuErrorModel {
 public:
  struct Params {
    double rate_hz = 200.0;
    double gyro_noise_density = 3.39e-4;  ///< [rad/s/√Hz]
    double gyro_random_walk = 3.9e-5;     ///< [rad/s^2/√Hz]
    double gyro_turn_on_sigma = 0.0;      ///< [rad/s]
    double accel_noise_density = 4.0e-3;  ///< [m/s^2/√Hz]
    double accel_random_walk = 6.0e-3;    ///< [m/s^3/√Hz]
    double accel_turn_on_sigma = 0.0;     ///< [m/s^2]
  };
  ImuErrorModel(const Params& p, std::uint64_t seed);
  /// Corrupts one sample in place (true gyro [rad/s], true specific force [m/s^2]) and advances the
  /// biases by one sample period.
  void apply(Vec3* gyro, Vec3* accel);
  const Vec3& gyroBias() const { return bg_; }
  const Vec3& accelBias() const { return ba_; }

 private:
  Params p_;
  GaussianRng rng_;
  Vec3 bg_, ba_;
  double sg_, sa_, swg_, swa_;  // discrete sigmas
};

}  // namespace pcvpc::sim
