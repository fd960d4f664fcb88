// ReferenceGenerator: virtual-camera references against geometry, attitude from acceleration,
// reference image conversion, and consistency with the rotation-compensated image of the model.
#include <gtest/gtest.h>

#include <random>

#include "model_loop.hpp"
#include "pcvpc/controller/mpc_controller.hpp"
#include "pcvpc/controller/reference_generator.hpp"
#include "pcvpc/model/bearing.hpp"
#include "pcvpc/model/gate_course.hpp"
#include "pcvpc/model/mission.hpp"

namespace pcvpc::controller {
namespace {

TEST(ReferenceGenerator, AttitudeFromAccelerationAlignsThrustAndHeading) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> a(-8.0, 8.0), yaw(-M_PI, M_PI);
  for (int i = 0; i < 200; ++i) {
    const Vec3 acc(a(rng), a(rng), 0.5 * a(rng));
    const double psi = yaw(rng);
    const model::Quat q = ReferenceGenerator::attitudeFromAcceleration(acc, psi);
    const Vec3 thrust = acc + Vec3(0, 0, model::kGravity);
    EXPECT_LT(((q * Vec3::UnitZ()) - thrust.normalized()).norm(), 1e-12);
    // Body x lies in the vertical plane of the heading, pointing forward.
    const Vec3 xb = q * Vec3::UnitX();
    const Vec3 h(std::cos(psi), std::sin(psi), 0.0);
    EXPECT_NEAR(xb.dot(Vec3::UnitZ().cross(h)), 0.0, 1e-12);
    EXPECT_GT(xb.dot(h), 0.0);
  }
  // Hover: level with the yaw.
  const model::Quat q0 = ReferenceGenerator::attitudeFromAcceleration(Vec3::Zero(), 0.7);
  EXPECT_NEAR(model::yawOf(q0), 0.7, 1e-12);
  EXPECT_NEAR(model::eulerZyxOf(q0).head<2>().norm(), 0.0, 1e-12);
}

TEST(ReferenceGenerator, VirtualCameraFeatureIsWhatALevelBodyAtThePointWouldSee) {
  // Oracle: the model's rotation-compensated image of the real bearing seen from a body at p with
  // identity attitude equals (s*, d*).
  const model::CameraMount mount;
  const model::PcvpcModel model(mount);
  const Vec3 landmark(6, 0, 3);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> x(-3, 3), y(-5, 5), z(2, 4);
  for (int i = 0; i < 100; ++i) {
    const Vec3 p(x(rng), y(rng), z(rng));
    Vec2 s;
    double d;
    ReferenceGenerator::virtualCameraFeature(p, landmark, mount, &s, &d);
    const State st =
        bench::stateFromGeometry(p, Vec3::Zero(), model::Quat::Identity(), landmark, mount);
    const model::StateView v = model::unpackState(st);
    EXPECT_LT((model.compensatedImage(v.q_wb, v.q_cl) - s).norm(), 1e-12);
    EXPECT_NEAR(v.d, d, 1e-12);
    // s* for a point straight in front (camera centre on the x axis through the landmark) is 0.
  }
  Vec2 s;
  double d;
  ReferenceGenerator::virtualCameraFeature(landmark - Vec3(2, 0, 0) - mount.p_cb_b, landmark, mount,
                                           &s, &d);
  EXPECT_LT(s.norm(), 1e-12);
  EXPECT_NEAR(d, 2.0, 1e-12);
}

TEST(ReferenceGenerator, CompensatedImageDoesNotDependOnAttitudeForFixedPosition) {
  // The rotation compensation (eq. (9)) makes s_c* a function of the relative position only (up
  // to the small lever arm of the camera): rotating the body about the camera centre leaves it.
  const model::CameraMount mount;
  const model::PcvpcModel model(mount);
  const Vec3 landmark(6, 0, 3);
  const Vec3 cam_centre(0.0, 2.0, 3.3);
  Vec2 s_ref = Vec2::Zero();
  for (int i = 0; i < 5; ++i) {
    const model::Quat q = model::fromEulerZyx(0.2 * i - 0.4, 0.1 * i - 0.2, 0.3 * i - 0.5);
    const Vec3 p = cam_centre - q * mount.p_cb_b;
    const model::StateView v =
        model::unpackState(bench::stateFromGeometry(p, Vec3::Zero(), q, landmark, mount));
    const Vec2 s = model.compensatedImage(v.q_wb, v.q_cl);
    if (i == 0) s_ref = s;
    EXPECT_LT((s - s_ref).norm(), 1e-12);
  }
}

TEST(ReferenceGenerator, ReferenceImageIsConvertedToTheVirtualCamera) {
  MissionParams m;
  m.type = "reference_image";
  const model::CameraMount mount;
  // A detection taken from a known pose: the reference must equal the virtual-camera feature of
  // that pose.
  const Vec3 landmark(6, 0, 3), p(1.0, 1.5, 2.6);
  const model::Quat q = model::fromEulerZyx(0.1, -0.15, -0.3);
  const Vec3 p_c = bench::landmarkInCamera(p, q, landmark, mount);
  m.ref_bearing_c = p_c.normalized();
  m.ref_distance_m = p_c.norm();
  m.ref_q_wb = q;
  const ReferenceGenerator gen(m, mount);
  HorizonReference ref;
  gen.generate(1.0, 20, 0.05, &ref);
  Vec2 s;
  double d;
  ReferenceGenerator::virtualCameraFeature(p + q * mount.p_cb_b - mount.p_cb_b, landmark, mount, &s,
                                           &d);
  EXPECT_LT((ref.s_star[0] - s).norm(), 1e-12);
  EXPECT_NEAR(ref.d_star[20], d, 1e-12);
  EXPECT_NEAR(model::yawOf(ref.q_star[5]), -0.3, 1e-12);
  EXPECT_NEAR(ref.v_star[3].norm(), 0.0, 0.0);
}

TEST(ReferenceGenerator, TrajectoryReferenceUsesVelocityAccelerationAndHeading) {
  MissionParams m;
  m.type = "trajectory";
  m.trajectory = "arc";  // the default arc: the paper's quarter circle
  m.speed_mps = 8.0;
  const model::CameraMount mount;
  const ReferenceGenerator gen(m, mount);
  HorizonReference ref;
  const double t0 = 1.3;
  gen.generate(t0, 20, 0.05, &ref);
  for (int k = 0; k <= 20; ++k) {
    const auto smp = gen.trajectory()->sample(t0 + 0.05 * k);
    EXPECT_LT((ref.v_star[k] - smp.v_w).norm(), 1e-12);
    EXPECT_NEAR(model::yawOf(ref.q_star[k]), smp.yaw, 1e-9);
    const Vec3 thrust = smp.a_w + Vec3(0, 0, model::kGravity);
    EXPECT_NEAR(ref.u_star[k][0], thrust.norm(), 1e-12);
    EXPECT_LT((ref.q_star[k] * Vec3::UnitZ() - thrust.normalized()).norm(), 1e-12);
    // The reference body rate turns the heading at the trajectory's yaw rate.
    EXPECT_NEAR((ref.q_star[k] * Vec3(ref.u_star[k].tail<3>())).z(), smp.yaw_rate, 1e-12);
  }
  // Gate reach: constant.
  MissionParams g;
  const ReferenceGenerator gg(g, mount);
  gg.generate(3.0, 20, 0.05, &ref);
  EXPECT_EQ(ref.num_nodes, 21);
  EXPECT_LT(ref.s_star[10].norm(), 1e-15);
  EXPECT_DOUBLE_EQ(ref.d_star[10], 2.0);
}

TEST(ReferenceGenerator, TrajectoryReferenceSeesOnlyThePathRelativeToTheLandmark) {
  // The world trajectory (landmark at two different places) seen by the virtual camera gives the
  // generator's reference, which never learns where the landmark is.
  MissionParams m;
  m.type = "trajectory";
  m.arc.centre_l = Vec2(-1.0, 0.5);
  m.arc.height_m = 1.0;
  m.arc.radius_m = 6.0;
  m.speed_mps = 5.0;
  const model::CameraMount mount;
  const ReferenceGenerator gen(m, mount);
  HorizonReference ref;
  gen.generate(0.7, 20, 0.05, &ref);
  for (const Vec3& landmark : {Vec3(6, 0, 3), Vec3(-40, 12, 1)}) {
    const auto world = model::makeTrajectory(m, landmark);
    for (int k = 0; k <= 20; ++k) {
      Vec2 s;
      double d;
      ReferenceGenerator::virtualCameraFeature(world->sample(0.7 + 0.05 * k).p_w, landmark, mount,
                                               &s, &d);
      EXPECT_LT((ref.s_star[k] - s).norm(), 1e-12);
      EXPECT_NEAR(ref.d_star[k], d, 1e-12);
    }
  }
}

// A full circle of radius 4 m around the landmark, from its −x side, heading fixed at 0 (+x_W).
model::ArcPath landmarkCentredCircle() {
  model::ArcPath a;
  a.radius_m = 4.0;
  a.phi_start_rad = M_PI;
  a.phi_end_rad = -M_PI;
  a.heading = "fixed";
  return a;
}

TEST(ReferenceGenerator, TheHeadingCameraSeesTheLandmarkAllRoundAnOrbitAsALevelBodyWould) {
  // A full circle facing the landmark centre, 1.5 m above it. The paper's world-aligned camera
  // has no image on the far half; the heading camera's s* at node k is what the real camera of a
  // level body at the node's position with the horizon's first reference heading sees.
  MissionParams m;
  m.type = "trajectory";
  m.arc.height_m = 1.5;
  m.arc.radius_m = 6.0;
  m.arc.phi_start_rad = M_PI;
  m.arc.phi_end_rad = -M_PI;
  m.arc.heading = "landmark";
  m.speed_mps = 6.0;
  const model::CameraMount mount;
  ReferenceGenerator paper(m, mount), heading(m, mount);
  heading.setHeadingVirtualCamera(true);
  EXPECT_TRUE(heading.headingVirtualCamera());
  EXPECT_FALSE(paper.headingVirtualCamera());
  EXPECT_LT(paper.virtualCameraFrame(3.0).angularDistance(mount.q_bc), 1e-12);
  const model::PcvpcModel model(mount);
  const double T = heading.trajectory()->duration();
  int paper_unusable = 0;
  HorizonReference ref;
  for (double t = 0.0; t < T; t += T / 50.0) {
    paper_unusable += paper.generate(t, 20, 0.05, &ref) ? 0 : 1;
    ASSERT_TRUE(heading.generate(t, 20, 0.05, &ref)) << t;
    const double yaw0 = heading.trajectory()->sample(t).yaw;
    const model::Quat q_level(Eigen::AngleAxisd(yaw0, Vec3::UnitZ()));
    EXPECT_LT(heading.virtualCameraFrame(t).angularDistance(q_level * mount.q_bc), 1e-12);
    for (int k = 0; k <= 20; ++k) {
      const Vec3 p = heading.trajectory()->sample(t + 0.05 * k).p_w;
      const State st = bench::stateFromGeometry(p, Vec3::Zero(), q_level, Vec3::Zero(), mount);
      const model::StateView v = model::unpackState(st);
      const Vec3 n = v.q_cl * Vec3::UnitZ();
      EXPECT_LT((ref.s_star[k] - n.head<2>() / n.z()).norm(), 1e-9) << t << " " << k;
      EXPECT_NEAR(ref.d_star[k], v.d, 1e-9);
    }
    // A level body facing the landmark at node 0 sees it straight ahead, below the centre.
    EXPECT_NEAR(ref.s_star[0].x(), 0.0, 1e-6);
    EXPECT_GT(ref.s_star[0].y(), 0.0);
  }
  EXPECT_GT(paper_unusable, 10);  // the far half of the circle
  // Gate reach has no trajectory heading: the flag is ignored.
  MissionParams g;
  ReferenceGenerator gate(g, mount);
  gate.setHeadingVirtualCamera(true);
  EXPECT_FALSE(gate.headingVirtualCamera());
}

TEST(ReferenceGenerator, APointAtOrBehindTheCameraPlaneIsReportedNotDividedBy) {
  // [·]_z divides by the optical-axis component: beside the landmark (z = 0) it would be ±inf,
  // behind it finite but mirrored. Both are reported unusable, s* NaN, never a number.
  const model::CameraMount mount;
  const Vec3 landmark(6, 0, 3);
  Vec2 s;
  double d;
  EXPECT_TRUE(ReferenceGenerator::virtualCameraFeature(Vec3(2, 0.5, 3), landmark, mount, &s, &d));
  EXPECT_TRUE(s.allFinite());
  // The camera centre level with the landmark (p_c,z = 0), and past it.
  for (const Vec3& p : {Vec3(landmark.x() - mount.p_cb_b.x(), 3.0, 3.0), Vec3(9, 0.5, 3)}) {
    EXPECT_FALSE(ReferenceGenerator::virtualCameraFeature(p, landmark, mount, &s, &d)) << p.x();
    EXPECT_TRUE(s.array().isNaN().all()) << p.x();
    EXPECT_GT(d, 0.0);
  }
  // A trajectory passing the landmark: the circle of radius 4 about (0, 0, 3) with the landmark
  // at its centre is in front of the virtual camera (facing +x_W) only on the circle's −x half.
  MissionParams m;
  m.type = "trajectory";
  m.arc = landmarkCentredCircle();
  m.speed_mps = 2.0;
  m.ramp_fraction = 0.15;
  const ReferenceGenerator gen(m, mount);
  HorizonReference ref;
  int usable = 0, unusable = 0;
  for (double t = 0.0; t < gen.trajectory()->duration(); t += 0.25) {
    const bool ok = gen.generate(t, 20, 0.05, &ref);
    bool in_front = true;
    for (int k = 0; k <= 20; ++k) {
      // Relative to the landmark: the camera centre on its −x side.
      const Vec3 p = gen.trajectory()->sample(t + 0.05 * k).p_w + mount.p_cb_b;
      in_front = in_front && p.x() < -1e-2;
      if (!ok) continue;
      EXPECT_TRUE(ref.s_star[k].allFinite()) << t << " " << k;
    }
    if (in_front) {
      EXPECT_TRUE(ok) << t;
    }
    ++(ok ? usable : unusable);
  }
  EXPECT_GT(usable, 0);
  EXPECT_GT(unusable, 0);
  // The reference image mission: a detection whose bearing the virtual camera sees behind it.
  MissionParams r;
  r.type = "reference_image";
  r.ref_bearing_c = Vec3(0, 0, 1);                   // straight along the optical axis ...
  r.ref_q_wb = model::fromEulerZyx(0.0, 0.0, M_PI);  // ... of a camera facing −x_W
  EXPECT_TRUE(ReferenceGenerator(r, mount).generate(0.0, 20, 0.05, &ref) == false);
  r.ref_q_wb = model::Quat::Identity();
  EXPECT_TRUE(ReferenceGenerator(r, mount).generate(0.0, 20, 0.05, &ref));
}

/// Counts calls and hands over to the configured solver.
class CountingSolver : public OcpSolver {
 public:
  explicit CountingSolver(std::unique_ptr<OcpSolver> inner, int* calls)
      : inner_(std::move(inner)), calls_(calls) {}
  std::string name() const override { return "counting"; }
  SolveResult solve(OcpProblem& problem, Eigen::VectorXd& U, bool warm) override {
    ++*calls_;
    return inner_->solve(problem, U, warm);
  }

 private:
  std::unique_ptr<OcpSolver> inner_;
  int* calls_;
};

TEST(MpcController, DoesNotSolveAgainstAnUnusableReference) {
  ControllerParams p;
  p.mission.type = "trajectory";
  p.mission.arc = landmarkCentredCircle();  // behind the camera on the circle's +x half
  p.mission.speed_mps = 2.0;
  p.mission.ramp_fraction = 0.15;
  const Vec3 landmark(0, 0, 3);
  int calls = 0;
  const OcpProblem dims(p.ocp, p.camera_mount);
  MpcController mpc(p, std::make_unique<CountingSolver>(makeSolver(p.solver, dims), &calls));
  const State x = bench::stateFromGeometry(Vec3(-4, 0, 3), Vec3::Zero(), model::Quat::Identity(),
                                           landmark, p.camera_mount);
  const Plan& first = mpc.solve(x, Vec3::Zero(), 1000000, 0.0);  // at (−4, 0, 3): in front
  EXPECT_EQ(calls, 1);
  EXPECT_TRUE(first.reference_valid);
  EXPECT_TRUE(first.cold_start);
  const std::array<Input, kMaxHorizon> u_first = first.u;
  // Half-way round the circle the reference point is behind the virtual camera.
  const double t_half = 0.5 * mpc.referenceGenerator().trajectory()->duration();
  const Plan& bad = mpc.solve(x, Vec3::Zero(), 2000000, t_half);
  EXPECT_EQ(calls, 1);  // the solver was not asked
  EXPECT_FALSE(bad.reference_valid);
  EXPECT_TRUE(bad.fallback);
  EXPECT_EQ(bad.status, SolveStatus::kFailedShifted);
  EXPECT_EQ(mpc.failures(), 0);  // not the solver's failure
  for (int k = 0; k < bad.horizon; ++k) EXPECT_EQ(bad.u[k], u_first[k]) << k;  // kept as it was
  EXPECT_EQ(bad.start_utime, 1000000);
  const Plan& again = mpc.solve(x, Vec3::Zero(), 3000000, 0.0);
  EXPECT_EQ(calls, 2);
  EXPECT_TRUE(again.reference_valid);
  EXPECT_FALSE(again.cold_start);  // warm from the last solved plan
}

TEST(ReferenceGenerator, WaypointMissionAndBadMissionsAreRejected) {
  MissionParams m;
  m.type = "trajectory";
  m.trajectory = "waypoints";
  // (0, 0, 3), (2, 0, 3), (2, 2, 3) in the world with the landmark at (6, 0, 3).
  m.waypoints_l = {-6, 0, 0, -4, 0, 0, -4, 2, 0};
  m.speed_mps = 1.0;
  const ReferenceGenerator gen(m, model::CameraMount());
  HorizonReference ref;
  gen.generate(0.0, 20, 0.05, &ref);
  Vec2 s;
  double d;
  ReferenceGenerator::virtualCameraFeature(Vec3(0, 0, 3), Vec3(6, 0, 3), model::CameraMount(), &s,
                                           &d);
  EXPECT_LT((ref.s_star[0] - s).norm(), 1e-12);
  m.waypoints_l = {-6, 0, 0};
  EXPECT_THROW(ReferenceGenerator(m, model::CameraMount()), std::invalid_argument);
}

/// Two upright gates facing +x_W (z_L = +x_W), 8 m apart, each tag 1.55 m above its opening;
/// the first tag is the origin; start 7 m before gate 1 at its height.
MissionParams twoGateCourse() {
  MissionParams m;
  m.type = "trajectory";
  m.trajectory = "gates";
  m.speed_profile = "thrust_limited";
  m.speed_mps = 4.0;
  m.thrust_margin_m_s2 = 5.0;
  const double q[4] = {0.5, -0.5, 0.5, -0.5};
  m.course_start_l = Vec3(-7.0, 0.0, -1.55);
  m.course_gates_l = {0.0, 0.0, -1.55, q[0], q[1], q[2], q[3],
                      8.0, 0.0, -0.55, q[0], q[1], q[2], q[3]};
  m.course_tags_l = {0.0, 0.0, 0.0, q[0], q[1], q[2], q[3], 8.0, 0.0, 1.0, q[0], q[1], q[2], q[3]};
  m.course_tag_ids = {4, 5};
  return m;
}

TEST(ReferenceGenerator, GateSequenceIsExpressedRelativeToTheCurrentTargetTag) {
  const model::CameraMount mount;
  const MissionParams mission = twoGateCourse();
  ReferenceGenerator gen(mission, mount);
  ASSERT_TRUE(gen.isGateSequence());
  EXPECT_EQ(gen.courseIndexOfTag(5), 1);
  EXPECT_EQ(gen.courseIndexOfTag(0), -1);
  const auto* course = dynamic_cast<const model::GateCourseTrajectory*>(gen.trajectory());
  ASSERT_NE(course, nullptr);
  const std::vector<model::CourseGate> gates = model::courseGates(mission);
  // The reference passes each opening's centre along its normal.
  for (std::size_t i = 0; i < gates.size(); ++i) {
    const model::TrajectorySample s = course->sample(course->gateTime(i));
    EXPECT_LT((s.p_w - gates[i].p_l).norm(), 1e-3) << i;
    EXPECT_GT(s.v_w.normalized().dot(gates[i].q_wl * Vec3::UnitZ()), 0.9999) << i;
  }
  const auto expectFeature = [&](double t, int target, const HorizonReference& r) {
    // Oracle: the line of sight from the reference camera to the target tag, in the tag frame
    // (landmark frame set) at node 0.
    const model::TrajectorySample s = course->sample(t);
    const model::Quat q = ReferenceGenerator::attitudeFromAcceleration(s.a_w, s.yaw);
    const Vec3 b = gates[target].tag_p_l - (s.p_w + q * mount.p_cb_b);
    const Vec3 b_t = gates[target].q_wt.conjugate() * b;
    EXPECT_NEAR(r.d_star[0], b.norm(), 1e-9);
    EXPECT_LT((r.s_star[0] - Vec2(b_t.x() / b_t.z(), b_t.y() / b_t.z())).norm(), 1e-9);
  };
  HorizonReference r;
  gen.setLandmarkFrame(gates[0].q_wt);  // the estimate's frame = the map's: no heading turn
  ASSERT_TRUE(gen.generate(0.0, 20, 0.05, &r));
  expectFeature(0.0, 0, r);
  EXPECT_FALSE(r.blind[0]);  // 7 m away, tag in view
  // Under the first tag (its gate's crossing) the reference has it out of view: blind.
  const double t1 = course->gateTime(0);
  ASSERT_TRUE(gen.generate(t1, 20, 0.05, &r));
  EXPECT_TRUE(r.blind[0]);
  // Handover: relative to the second tag, 8 m ahead and in view.
  gen.setTarget(1);
  EXPECT_EQ(gen.target(), 1);
  EXPECT_LT((gen.targetOffset() - gates[1].tag_p_l).norm(), 1e-12);
  gen.setLandmarkFrame(gates[1].q_wt);
  ASSERT_TRUE(gen.generate(t1, 20, 0.05, &r));
  EXPECT_FALSE(r.blind[0]);
  expectFeature(t1, 1, r);
  // A heading error of the estimated tag frame turns the world quantities with it.
  const HorizonReference straight = r;
  const double err = 10.0 * M_PI / 180.0;
  gen.setLandmarkFrame(model::Quat(Eigen::AngleAxisd(err, Vec3::UnitZ())) * gates[1].q_wt);
  ASSERT_TRUE(gen.generate(t1, 20, 0.05, &r));
  for (int k = 0; k <= 20; k += 5) {
    EXPECT_LT((r.v_star[k] - Eigen::AngleAxisd(err, Vec3::UnitZ()) * straight.v_star[k]).norm(),
              1e-9);
    EXPECT_NEAR(model::yawOf(r.q_star[k]) - model::yawOf(straight.q_star[k]), err, 1e-9);
    EXPECT_LT((r.s_star[k] - straight.s_star[k]).norm(), 1e-12);  // the image goal stays
  }
}

}  // namespace
}  // namespace pcvpc::controller
