// What a controller does after a failsafe and after a respawn: the reference restarts where the
// vehicle is on the path (oracle: the path sample the estimates were made from), and a respawned
// controller resumes its predecessor's mission from the checkpoint store (oracle: the mission time
// the predecessor would have had). The landmark-relative position an estimate implies is checked
// against the geometry the estimate was built from.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "model_loop.hpp"
#include "pcvpc/controller/controller_node.hpp"
#include "pcvpc/controller/mission_store.hpp"
#include "pcvpc/params/params.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"
#include "pcvpc/transport/publisher.hpp"

namespace pcvpc::controller {
namespace {

constexpr std::int64_t kT0 = 7'000'000;
const Vec3 kLandmark(6.0, 0.0, 3.0);  // world position; the controller sees only relative ones

ControllerParams arcParams() {
  ControllerParams p = params::loadParamsFromString<ControllerParams>(
      "mission: {type: trajectory, trajectory: arc, speed_mps: 4.0}\n");
  p.predict_solve_time = false;
  return p;
}

// An estimate of a vehicle at p_w (world), level with heading yaw, moving at v_w.
state_estimate_t estimateAt(std::int64_t utime, const Vec3& p_w, const Vec3& v_w, double yaw,
                            const model::CameraMount& mount) {
  const model::Quat q = model::fromEulerZyx(0.0, 0.0, yaw);
  const State x = bench::stateFromGeometry(p_w, v_w, q, kLandmark, mount);
  state_estimate_t e{};
  e.utime = utime;
  e.image_utime = utime;
  for (int i = 0; i < 3; ++i) e.v_w[i] = x[i];
  for (int i = 0; i < 4; ++i) e.q_wb[i] = x[3 + i];
  for (int i = 0; i < 4; ++i) e.q_cl[i] = x[7 + i];
  e.distance = x[11];
  e.feature_valid = true;
  return e;
}

// The estimate of a vehicle exactly on the path at mission time t.
state_estimate_t onPath(const ControllerNode& node, std::int64_t utime, double t) {
  const model::TrajectorySample s = node.mpc().referenceGenerator().trajectory()->sample(t);
  return estimateAt(utime, kLandmark + s.p_w, s.v_w, s.yaw, node.params().camera_mount);
}

void send(ControllerNode& node, const state_estimate_t& e, std::int64_t now,
          transport::Publisher& pub) {
  std::vector<std::uint8_t> b(static_cast<std::size_t>(e.getEncodedSize()));
  e.encode(b.data(), 0, static_cast<int>(b.size()));
  node.receive(transport::kStateEstimate, b.data(), static_cast<int>(b.size()), now, pub);
}

double lastReferenceTime(const transport::RecordingPublisher& pub) {
  double t = -1.0;
  for (const auto& r : pub.records) {
    if (r.channel != transport::kReference) continue;
    transport::InputCounters c;
    const auto m = transport::decodeChecked<reference_t>(
        r.data.data(), static_cast<int>(r.data.size()), transport::kNoReceiverClock, &c);
    if (m) t = m->mission_time_s;
  }
  return t;
}

TEST(MissionRecovery, LandmarkRelativePositionInvertsTheFeatureGeometry) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const model::CameraMount mount;
  for (int i = 0; i < 200; ++i) {
    const Vec3 rel(-2.0 - 6.0 * (u(rng) + 1.0), 4.0 * u(rng), 2.0 * u(rng));
    const double yaw = 0.4 * u(rng);
    const state_estimate_t e = estimateAt(kT0, kLandmark + rel, Vec3::Zero(), yaw, mount);
    EXPECT_LT((ControllerNode::landmarkRelativePosition(e, mount) - rel).norm(), 1e-9) << i;
  }
}

TEST(MissionRecovery, AfterAFailsafeTheReferenceRestartsWhereTheVehicleIsOnThePath) {
  for (const bool resync : {true, false}) {
    ControllerParams p = arcParams();
    p.resync_mission_clock = resync;
    ControllerNode node(p);
    node.setLog(nullptr);
    transport::RecordingPublisher pub;
    // Arm at the path's start and fly it for 0.8 s.
    std::int64_t now = kT0;
    for (; now <= kT0 + 800000; now += 20000)
      send(node, onPath(node, now, 1e-6 * (now - kT0)), now, pub);
    ASSERT_TRUE(node.missionStarted());
    // The estimator stops for 0.7 s: MODE_FAILSAFE at the 20 Hz tick 0.25 s later (mission time
    // 1.05 s). The autopilot holds; the vehicle got no further than the path's point at 1.2 s.
    node.publishCommand(kT0 + 1'050'000, pub);
    ASSERT_EQ(node.modes().mode(), ControlMode::kFailsafe);
    now = kT0 + 1'500'000;
    send(node, onPath(node, now, 1.2), now, pub);
    if (resync) {
      EXPECT_NEAR(lastReferenceTime(pub), 1.2, 0.011);  // the 10 ms search grid
      EXPECT_NEAR(node.missionTime(now), 1.2, 0.011);
    } else {
      EXPECT_NEAR(lastReferenceTime(pub), 1.5, 1e-9);  // 1.2 m ahead of the vehicle at 4 m/s
    }
  }
}

TEST(MissionRecovery, TheResyncNeverGoesBeforeTheFailsafeNorPastTheClock) {
  ControllerNode node(arcParams());
  node.setLog(nullptr);
  transport::RecordingPublisher pub;
  std::int64_t now = kT0;
  for (; now <= kT0 + 800000; now += 20000)
    send(node, onPath(node, now, 1e-6 * (now - kT0)), now, pub);
  node.publishCommand(kT0 + 1'050'000, pub);  // failsafe from mission time 1.05 s
  now = kT0 + 1'500'000;
  send(node, onPath(node, now, 0.3), now, pub);     // the estimate says "far back on the path"
  EXPECT_NEAR(lastReferenceTime(pub), 1.05, 1e-9);  // not before the failsafe began
}

Vec3 firstReferenceVelocity(const transport::RecordingPublisher& pub) {
  Vec3 v = Vec3::Constant(std::nan(""));
  for (const auto& r : pub.records) {
    if (r.channel != transport::kReference) continue;
    transport::InputCounters c;
    const auto m = transport::decodeChecked<reference_t>(
        r.data.data(), static_cast<int>(r.data.size()), transport::kNoReceiverClock, &c);
    if (m) v = Eigen::Map<const Vec3>(m->v_star[0].data());
  }
  return v;
}

// The autopilot braked the vehicle to half the path's speed while the estimate was gone. The
// resumed reference starts at that speed along the path (oracle: the path's own velocity there,
// halved), and its clock rises back to rate 1 at the catch-up acceleration: afterwards it runs
// at rate 1, later than the schedule by (1 − ṡ₀)² v_peak / (2 a_catch). With the catch-up off it
// resumes at the path's full speed, a velocity error of the whole deficit.
TEST(MissionRecovery, AResumedReferenceStartsAtTheVehiclesSpeedAlongThePath) {
  for (const double a_catch : {2.0, 0.0}) {
    ControllerParams p = arcParams();
    p.resume_catch_up_accel_mps2 = a_catch;
    ControllerNode node(p);
    node.setLog(nullptr);
    transport::RecordingPublisher pub;
    std::int64_t now = kT0;
    for (; now <= kT0 + 800000; now += 20000)
      send(node, onPath(node, now, 1e-6 * (now - kT0)), now, pub);
    node.publishCommand(kT0 + 1'050'000, pub);
    ASSERT_EQ(node.modes().mode(), ControlMode::kFailsafe);
    now = kT0 + 1'500'000;
    const model::Trajectory& path = *node.mpc().referenceGenerator().trajectory();
    state_estimate_t e = onPath(node, now, 1.2);
    const Vec3 v_path = path.sample(1.2).v_w;
    ASSERT_GT(v_path.norm(), 1.0);
    for (int i = 0; i < 3; ++i) e.v_w[i] = 0.5 * v_path[i];
    pub.records.clear();
    send(node, e, now, pub);
    EXPECT_NEAR(node.missionTime(now), 1.2, 0.011);
    const Vec3 v_star = firstReferenceVelocity(pub);
    if (a_catch == 0.0) {
      EXPECT_LT((v_star - v_path).norm(), 0.05 * v_path.norm());
      continue;
    }
    EXPECT_LT((v_star - 0.5 * v_path).norm(), 0.05 * v_path.norm());
    // The ramp: ṡ̈ = a_catch / v_peak (v_peak: the path's peak speed in the next 3 s).
    double v_peak = 0.0;
    for (double t = 1.2; t <= std::min(4.2, path.duration()); t += 0.05)
      v_peak = std::max(v_peak, path.sample(t).v_w.norm());
    const double rate_dot = a_catch / v_peak, ramp_s = 0.5 / rate_dot;
    const auto us = [](double s) { return static_cast<std::int64_t>(std::llround(1e6 * s)); };
    EXPECT_NEAR(node.missionTime(now + us(0.2)), 1.2 + 0.5 * 0.2 + 0.5 * rate_dot * 0.04, 0.011);
    const double late_s = 0.5 * 0.5 * 0.5 / rate_dot;  // (1 − ṡ₀)² / (2 s̈)
    for (const double after : {0.1, 1.0}) {
      const double t = ramp_s + after;  // seconds since the resume
      EXPECT_NEAR(node.missionTime(now + us(t)), 1.2 + t - late_s, 0.011) << after;
    }
  }
}

TEST(MissionRecovery, ARespawnedControllerResumesItsPredecessorsMission) {
  const ControllerParams p = arcParams();
  auto store = std::make_shared<MemoryMissionStore>();
  std::int64_t now = kT0;
  {
    ControllerNode first(p);
    first.setLog(nullptr);
    first.setMissionStore(store);
    transport::RecordingPublisher pub;
    for (; now <= kT0 + 1'000'000; now += 20000) {
      send(first, onPath(first, now, 1e-6 * (now - kT0)), now, pub);
    }
    ASSERT_TRUE(store->load().has_value());
    EXPECT_EQ(store->load()->t0_utime, kT0);
    EXPECT_GE(store->load()->mission_time_s, 0.9);
  }  // killed: no stop()
  // Respawned 0.3 s later, the vehicle where the path is then (the autopilot held the command).
  now = kT0 + 1'300'000;
  ControllerNode second(p);
  second.setLog(nullptr);
  second.setMissionStore(store);
  transport::RecordingPublisher pub;
  send(second, onPath(second, now, 1.3), now, pub);
  EXPECT_TRUE(second.missionStarted());
  EXPECT_NEAR(second.missionTime(now), 1.3, 0.011);
  EXPECT_NEAR(lastReferenceTime(pub), 1.3, 0.011);

  // Another mission (a different speed), or a checkpoint older than resume_max_gap_s: afresh.
  ControllerParams other = p;
  other.mission.speed_mps = 5.0;
  ControllerNode third(other);
  third.setLog(nullptr);
  third.setMissionStore(store);
  send(third, onPath(third, now + 20000, 1.3), now + 20000, pub);
  EXPECT_NEAR(third.missionTime(now + 40000), 0.02, 1e-9);
  ControllerNode late(p);
  late.setLog(nullptr);
  late.setMissionStore(store);
  const std::int64_t later = store->load()->saved_utime + 2'100'000;
  send(late, onPath(late, later, 1.3), later, pub);
  EXPECT_NEAR(late.missionTime(later), 0.0, 1e-9);  // armed afresh now
  // A clean stop removes the checkpoint.
  late.stop();
  EXPECT_FALSE(store->load().has_value());
}

TEST(MissionRecovery, FileStoreRoundTripsReplacesAndIgnoresGarbage) {
  const std::string dir = ::testing::TempDir() + "/mission_store_" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  FileMissionStore store(dir + "/checkpoint");
  EXPECT_FALSE(store.load().has_value());
  const MissionCheckpoint c{0xfedcba9876543210ULL, 1'700'000'000'123'456, 1'700'000'003'000'000,
                            2.123456789012345};
  store.save(c);
  auto back = store.load();
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->mission_id, c.mission_id);
  EXPECT_EQ(back->t0_utime, c.t0_utime);
  EXPECT_EQ(back->saved_utime, c.saved_utime);
  EXPECT_EQ(back->mission_time_s, c.mission_time_s);
  MissionCheckpoint d = c;
  d.mission_time_s = 3.0;
  store.save(d);
  EXPECT_EQ(store.load()->mission_time_s, 3.0);
  EXPECT_FALSE(std::filesystem::exists(dir + "/checkpoint.tmp"));
  std::ofstream(dir + "/checkpoint") << "not a checkpoint 1 2 3\n";
  EXPECT_FALSE(store.load().has_value());
  store.clear();
  EXPECT_FALSE(std::filesystem::exists(dir + "/checkpoint"));
  // Paths are per network namespace, bus and flight: two flights sharing a bus never share one.
  EXPECT_NE(FileMissionStore::defaultPath("udpm://239.255.76.67:7667?ttl=0"),
            FileMissionStore::defaultPath("udpm://239.255.76.67:7668?ttl=0"));
  EXPECT_NE(FileMissionStore::defaultPath("udpm://239.255.76.67:7667?ttl=0", 11),
            FileMissionStore::defaultPath("udpm://239.255.76.67:7667?ttl=0", 12));
  EXPECT_EQ(FileMissionStore::defaultPath("memq://").rfind("/dev/shm/pcvpc-mission-", 0), 0u);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pcvpc::controller
