#include "pcvpc/sim/sensors.hpp"

#include <cmath>

namespace pcvpc::sim {

namespace {
std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}
}  // namespace

std::uint64_t streamSeed(std::uint64_t seed, std::uint64_t stream_id) {
  return splitmix64(splitmix64(seed) ^ (stream_id * 0xd1b54a32d192ed03ULL));
}

double GaussianRng::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  // Box–Muller; u1 in (0, 1] so the log is finite.
  const double u1 = (static_cast<double>(eng_() >> 11) + 1.0) * 0x1.0p-53;
  const double u2 = static_cast<double>(eng_() >> 11) * 0x1.0p-53;
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_ = r * std::sin(2.0 * M_PI * u2);
  has_spare_ = true;
  return r * std::cos(2.0 * M_PI * u2);
}

ImuErrorModel::ImuErrorModel(const Params& p, std::uint64_t seed) : p_(p), rng_(seed) {
  bg_ = p_.gyro_turn_on_sigma * rng_.normal3();
  ba_ = p_.accel_turn_on_sigma * rng_.normal3();
  sg_ = p_.gyro_noise_density * std::sqrt(p_.rate_hz);
  sa_ = p_.accel_noise_density * std::sqrt(p_.rate_hz);
  swg_ = p_.gyro_random_walk / std::sqrt(p_.rate_hz);
  swa_ = p_.accel_random_walk / std::sqrt(p_.rate_hz);
}

void ImuErrorModel::apply(Vec3* gyro, Vec3* accel) {
  *gyro += bg_ + sg_ * rng_.normal3();
  *accel += ba_ + sa_ * rng_.normal3();
  bg_ += swg_ * rng_.normal3();
  ba_ += swa_ * rng_.normal3();
}

}  // namespace pcvpc::sim
