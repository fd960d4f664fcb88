// PenaltyOcpSolver, the fallback when the hard-FOV NLP has no solution: exact when the hard problem
// is feasible (oracle: the hard-constraint SLSQP solve of the same problem, and the plan rolled
// through the model independently), and, where it is not, a plan from the current state that
// brings the tag back instead of the shifted one (oracle: the violation of the inputs it started
// from, judged by the same independent roll-out).
#include <gtest/gtest.h>

#include <random>

#include "pcvpc/controller/mpc_controller.hpp"
#include "pcvpc/controller/ocp_solver.hpp"
#include "pcvpc/controller/penalty_solver.hpp"
#include "pcvpc/model/bearing.hpp"
#include "test_problems.hpp"

namespace pcvpc::controller {
namespace {

ControllerParams params() {
  ControllerParams prm;
  prm.ocp.perception_objective = false;
  prm.ocp.weights.q_q_per_rad2 = Vec3(2.0, 2.0, 20.0);
  prm.solver.cold_maxeval = 400;
  prm.solver.penalty_maxeval = 400;
  prm.solver.ftol_rel = 1e-10;
  return prm;
}

TEST(PenaltySolver, IsExactWhereTheHardProblemIsFeasible) {
  const ControllerParams prm = params();
  std::mt19937 rng(7);
  OcpProblem problem(prm.ocp, prm.camera_mount);
  auto hard = makeSolver(prm.solver, problem);
  PenaltyOcpSolver penalty(prm.solver, problem.numVariables(), problem.horizon());
  int compared = 0, active = 0;
  for (int trial = 0; compared < 6 && trial < 50; ++trial) {
    const double side = trial % 2 ? 1.0 : -1.0;
    const auto [x0, yaw0] = testing::edgeStart(rng, side);
    problem.setInitialState(x0);
    if (problem.maxFovViolation(testing::hoverInputs(problem.horizon()).data()) > 0.0) continue;
    testing::pullLandmarkOut(&problem, yaw0, side);
    Eigen::VectorXd u_hard = testing::hoverInputs(problem.horizon()),
                    u_pen = testing::hoverInputs(problem.horizon());
    const SolveResult h = hard->solve(problem, u_hard, false);
    if (!h.usable() || problem.maxFovViolation(u_hard.data()) > 1e-4) continue;
    const SolveResult p = penalty.solve(problem, u_pen, false);
    ASSERT_TRUE(p.usable()) << p.message;
    ++compared;
    if (problem.minImageMargin(u_hard.data()) < 0.02) ++active;
    // The same optimum: feasible (to the slack's resolution) and the same cost.
    EXPECT_LE(testing::planImageExcess(prm.ocp, prm.camera_mount, x0, u_pen), 2e-3) << trial;
    EXPECT_NEAR(p.cost, h.cost, 0.02 * h.cost + 1e-6) << trial;
  }
  EXPECT_EQ(compared, 6);
  EXPECT_GE(active, 3) << "the FOV constraint must be active in most cases to test exactness";
}

TEST(PenaltySolver, WhereTheHardProblemIsInfeasibleItBringsTheTagBack) {
  // The tag already past the bound (s_y = 0.75 > 0.5) and moving further out (climbing at 3 m/s,
  // 3 m away): no input can make
  // node 1 feasible, so the hard NLP is infeasible; the controller used to publish the shifted
  // plan. MpcController now returns the penalty solve's plan.
  ControllerParams prm;
  prm.solver.penalty_fallback = true;
  prm.solver.penalty_maxeval = 200;
  MpcController mpc(prm);
  const State x0 = model::packState(Vec3(0.0, 0.0, 3.0), model::Quat::Identity(),
                                    model::bearingQuatFromImage(Vec2(0.1, 0.75)), 3.0);
  const Plan& plan = mpc.solve(x0, Vec3::Zero(), 1000000, 0.0);
  ASSERT_EQ(plan.status, SolveStatus::kPenalty)
      << plan.message << " violation " << plan.max_violation;
  EXPECT_FALSE(plan.fallback);
  EXPECT_EQ(mpc.failures(), 1);  // the hard solve's
  EXPECT_EQ(mpc.penaltyPlans(), 1);
  EXPECT_EQ(mpc.shiftedPlans(), 0);
  Eigen::VectorXd U(kNu * plan.horizon);
  for (int k = 0; k < plan.horizon; ++k) U.segment<kNu>(kNu * k) = plan.u[k];
  const double start =
      testing::planImageExcess(prm.ocp, prm.camera_mount, x0, testing::hoverInputs(plan.horizon));
  const double pen_all = testing::planImageExcess(prm.ocp, prm.camera_mount, x0, U);
  const double pen_late =
      testing::planImageExcess(prm.ocp, prm.camera_mount, x0, U, plan.horizon / 2);
  EXPECT_GT(start, 0.1);  // hover lets the tag drift further out
  EXPECT_LT(pen_all, start);
  EXPECT_LE(pen_late, 1e-3) << "back inside the bound by the second half of the horizon";
}

}  // namespace
}  // namespace pcvpc::controller
