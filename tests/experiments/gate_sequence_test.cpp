// Gate sequences flown on the lockstep runner (deterministic), judged from the truth: the slalom
// and the loop are flown through every opening in order, with the current target tag out of view
// for at most the bounded passage (1.0 s); with the camera tilted up 20° the slalom is flown at a
// 10 m/s cap, over a second faster than the level camera's 4 m/s; without the handover (the
// estimator never hands over: handover distance 0.1 m) the slalom is not flown — the feature of the
// first tag is lost behind it and the controller falls back to its failsafe.
#include <gtest/gtest.h>

#include "pcvpc/experiments/fastest_arc.hpp"
#include "pcvpc/experiments/gate_sequence.hpp"
#include "pcvpc/model/gate_course.hpp"

namespace pcvpc::experiments {
namespace {

runner::TrialConfig courseTrial(const std::string& name, const runner::StackParams& stack) {
  runner::TrialConfig c;
  c.stack = stack;
  c.stack.controller.ocp.landmark_orientation_objective = true;
  c.mission =
      runner::missionFor(courseFlight(sim::loadScenario(name)), c.stack.controller.camera_mount);
  c.seed = 1;
  c.controller_log = false;
  return c;
}

SequenceJudgement fly(const runner::TrialConfig& c) {
  const runner::TrialOutcome out = runner::runTrial(c);
  const ImageBounds image = ImageBounds::of(c.stack.sim.camera, c.stack.controller.ocp);
  const bool crashed = out.summary.sim_state == "failed";
  return judgeSequence(c.mission.scenario, out.evaluator->track(), c.stack.controller.camera_mount,
                       image, crashed, c.stack.estimator.handover_distance_m);
}

TEST(GateSequence, CoursesAreFlownThroughEveryOpeningInOrderWithABoundedBlindPassage) {
  for (const char* name : {"slalom_3_gates", "loop_4_gates"}) {
    const runner::TrialConfig c = courseTrial(name, runner::StackParams());
    const std::size_t n = courseWorld(c.mission.scenario).gates.size();
    const SequenceJudgement j = fly(c);
    EXPECT_TRUE(j.success) << name;
    EXPECT_FALSE(j.crashed) << name;
    ASSERT_EQ(j.crossings.size(), n) << name;
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT_TRUE(j.crossings[i].inside) << name << " gate " << i;
      EXPECT_GT(j.crossings[i].margin_m, 0.15) << name << " gate " << i;
    }
    EXPECT_GT(j.blind_s_max, 0.1) << name;  // the tag above the opening does leave the view
    EXPECT_LE(j.blind_s_max, kMaxBlindS) << name;
    // Not faster than the reference: its time from the mission start to the last gate.
    const auto traj = c.mission.scenario.trajectory();
    const auto* course = dynamic_cast<const model::GateCourseTrajectory*>(traj.get());
    ASSERT_NE(course, nullptr);
    EXPECT_NEAR(j.course_time_s, course->gateTime(n - 1), 0.3) << name;
  }
}

TEST(GateSequence, WithTheCameraTiltedUpTheSlalomIsFlownFaster) {
  // The camera tilted up 20° keeps the first tag in view through the start's acceleration: the
  // 10 m/s cap (thrust margin 4 m/s²) is flown, faster than the level camera's 4 m/s course.
  const runner::StackParams stack = withCameraUptilt(runner::StackParams(), 20.0);
  sim::Scenario s = sim::loadScenario("slalom_3_gates");
  s.mission.speed_mps = 10.0;
  s.mission.thrust_margin_m_s2 = 4.0;
  s.deriveFromMission();
  runner::TrialConfig c = courseTrial("slalom_3_gates", stack);
  c.mission = runner::missionFor(courseFlight(s), stack.controller.camera_mount);
  const SequenceJudgement j = fly(c);
  EXPECT_TRUE(j.success);
  EXPECT_EQ(j.gates_inside, 3);
  EXPECT_LE(j.blind_s_max, kMaxBlindS);
  const SequenceJudgement level = fly(courseTrial("slalom_3_gates", runner::StackParams()));
  EXPECT_LT(j.course_time_s, level.course_time_s - 1.0);
}

TEST(GateSequence, WithoutTheHandoverTheSlalomIsNotFlown) {
  runner::StackParams stack;
  stack.estimator.handover_distance_m = 0.1;  // the feature never leaves the first tag
  const SequenceJudgement j = fly(courseTrial("slalom_3_gates", stack));
  EXPECT_FALSE(j.success);
  EXPECT_LT(j.gates_inside, 3);
  EXPECT_GT(j.blind_s_max, kMaxBlindS);
}

}  // namespace
}  // namespace pcvpc::experiments
