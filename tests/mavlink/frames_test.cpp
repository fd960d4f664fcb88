// NED/FRD ↔ W/B against rotations worked out by hand (DESIGN §2: W x east, y north, z up; B x
// forward, y left, z up; PX4: NED world, FRD body). Each expectation is a vector written down
// from the geometry of the case, not the code's own inverse.
#include <gtest/gtest.h>

#include <cmath>

#include "pcvpc/mavlink/frames.hpp"

namespace pcvpc::mavlink {
namespace {

constexpr double kTol = 1e-12;
const double kDeg = M_PI / 180.0;

void expectVec(const Vec3& got, const Vec3& want, const char* what) {
  EXPECT_NEAR((got - want).norm(), 0.0, 1e-9)
      << what << ": got " << got.transpose() << ", want " << want.transpose();
}

Quat aboutAxis(double angle, const Vec3& axis) { return Quat(Eigen::AngleAxisd(angle, axis)); }

TEST(MavlinkFrames, VelocityNedIsEastNorthUpInW) {
  // 1 m/s north, 2 m/s east, 3 m/s down: W x (east) 2, y (north) 1, z (up) −3.
  expectVec(nedToW(Vec3(1, 2, 3)), Vec3(2, 1, -3), "NED → W");
  // And W's (2, 1, −3) is that NED velocity.
  expectVec(wToNed(Vec3(2, 1, -3)), Vec3(1, 2, 3), "W → NED");
}

TEST(MavlinkFrames, BodyRatesAndImuFrdToFlu) {
  // FRD roll rate p about forward is B's about forward; pitch about right is minus B's about
  // left; yaw about down is minus B's about up.
  expectVec(frdToB(Vec3(0.1, 0.2, 0.3)), Vec3(0.1, -0.2, -0.3), "rates");
  // Hovering, the accelerometer reads the reaction to gravity, up: −9.81 along FRD's z (down),
  // +9.81 along B's z (imu_t: "hover reads (0, 0, +9.81)").
  expectVec(frdToB(Vec3(0, 0, -9.81)), Vec3(0, 0, 9.81), "hover specific force");
  expectVec(bToFrd(Vec3(0.1, -0.2, -0.3)), Vec3(0.1, 0.2, 0.3), "B → FRD");
}

TEST(MavlinkFrames, LevelFacingNorthIsYawPlusNinetyInW) {
  // PX4 identity: FRD aligned with NED, nose north. In W the nose (B's x) points north = +y_W,
  // B's left (y) points west = −x_W, B's z up.
  const Quat q_wb = attitudeToW(Quat::Identity());
  expectVec(q_wb * Vec3::UnitX(), Vec3(0, 1, 0), "nose");
  expectVec(q_wb * Vec3::UnitY(), Vec3(-1, 0, 0), "left");
  expectVec(q_wb * Vec3::UnitZ(), Vec3(0, 0, 1), "up");
  EXPECT_NEAR(yawW(q_wb), M_PI / 2, kTol);
}

TEST(MavlinkFrames, LevelFacingEastIsTheIdentityInW) {
  // PX4 yaw +90° (clockwise seen from above, NED about down): nose east.
  const Quat q_ned_frd = aboutAxis(90 * kDeg, Vec3::UnitZ());
  const Quat q_wb = attitudeToW(q_ned_frd);
  EXPECT_NEAR(std::abs(q_wb.w()), 1.0, 1e-12);
  EXPECT_NEAR(yawW(q_wb), 0.0, kTol);
  // Facing south (PX4 yaw 180°): W yaw −90°.
  EXPECT_NEAR(yawW(attitudeToW(aboutAxis(180 * kDeg, Vec3::UnitZ()))), -M_PI / 2, 1e-9);
  // Facing west (PX4 yaw −90°): W yaw 180° (π, in (−π, π]).
  EXPECT_NEAR(yawW(attitudeToW(aboutAxis(-90 * kDeg, Vec3::UnitZ()))), M_PI, 1e-9);
}

TEST(MavlinkFrames, PitchUpAndRollRightAsWorkedOut) {
  // Nose up 10° facing north (PX4 pitch +10° about FRD's right): the nose points north and up,
  // NED (cos10, 0, −sin10), in W (0, cos10, sin10).
  const Quat pitch = attitudeToW(aboutAxis(10 * kDeg, Vec3::UnitY()));
  expectVec(pitch * Vec3::UnitX(), Vec3(0, std::cos(10 * kDeg), std::sin(10 * kDeg)),
            "pitched nose");
  // Right wing down 20° facing north (PX4 roll +20°): FRD's right axis points east and down,
  // NED (0, cos20, sin20); B's left axis is its opposite, in W (−cos20, 0, sin20): west and up.
  const Quat roll = attitudeToW(aboutAxis(20 * kDeg, Vec3::UnitX()));
  expectVec(roll * Vec3::UnitY(), Vec3(-std::cos(20 * kDeg), 0, std::sin(20 * kDeg)),
            "rolled left");
  expectVec(roll * Vec3::UnitX(), Vec3(0, 1, 0), "rolled nose");
}

TEST(MavlinkFrames, AttitudeToNedGivesThePx4QuaternionOfAHandWorkedPose) {
  // W yaw 0 (nose east) is PX4 yaw +90°: q_ned_frd = (cos45°, 0, 0, sin45°) up to sign.
  const Quat q = attitudeToNed(Quat::Identity());
  const Quat want = aboutAxis(90 * kDeg, Vec3::UnitZ());
  EXPECT_NEAR(std::abs(q.dot(want)), 1.0, 1e-12);
  // A body-frame velocity of PX4's, rotated by hand: nose east, flying east 2 m/s: NED (0, 2, 0)
  // in the body is 2 m/s forward.
  expectVec(frdToB(want.conjugate() * Vec3(0, 2, 0)), Vec3(2, 0, 0), "east at 2 m/s");
}

TEST(MavlinkFrames, WrapPiIsHalfOpen) {
  EXPECT_NEAR(wrapPi(3 * M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrapPi(-M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrapPi(-0.5), -0.5, 1e-15);
}

}  // namespace
}  // namespace pcvpc::mavlink
