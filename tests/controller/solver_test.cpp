// NLopt solvers on the PCVPC OCP: feasibility of returned plans, failure handling, warm start.
#include <gtest/gtest.h>

#include <random>

#include "pcvpc/controller/controller_node.hpp"
#include "pcvpc/controller/mpc_controller.hpp"
#include "pcvpc/controller/ocp_solver.hpp"
#include "pcvpc/controller/reference_generator.hpp"
#include "pcvpc/model/bearing.hpp"
#include "pcvpc/mpc_plan_t.hpp"
#include "test_problems.hpp"

namespace pcvpc::controller {
namespace {

using testing::randomState;

struct AlgoCase {
  const char* algorithm;
  const char* preconditioner;
};
void PrintTo(const AlgoCase& c, std::ostream* os) { *os << c.algorithm << "/" << c.preconditioner; }

class SolverFeasibility : public ::testing::TestWithParam<AlgoCase> {};

TEST_P(SolverFeasibility, ReturnedPlanMeetsFovAtEveryNode) {
  // Feasible by construction: a slowly moving vehicle whose hover warm start keeps the landmark in
  // view, but whose reference (heading turned 70° away from the landmark's side, large sideways
  // reference velocity, no perception objective) pulls the landmark out of the image.
  std::mt19937 rng(2024);
  ControllerParams prm;
  prm.ocp.perception_objective = false;
  prm.ocp.weights.q_q_per_rad2 = Vec3(2.0, 2.0, 20.0);
  prm.solver.algorithm = GetParam().algorithm;
  prm.solver.preconditioner = GetParam().preconditioner;
  prm.solver.maxeval = 300;
  prm.solver.ftol_rel = 1e-9;
  OcpProblem problem(prm.ocp, prm.camera_mount);
  auto solver = makeSolver(prm.solver, problem);
  int solved = 0, active = 0, trials = 0;
  while (trials < 6) {
    const double side = trials % 2 ? 1.0 : -1.0;
    const auto [x0, yaw0] = testing::edgeStart(rng, side);
    problem.setInitialState(x0);
    Eigen::VectorXd U = testing::hoverInputs(problem.horizon());
    if (problem.maxFovViolation(U.data()) > 0.0) continue;  // want a feasible warm start
    ++trials;
    testing::pullLandmarkOut(&problem, yaw0, side);
    const SolveResult res = solver->solve(problem, U, false);
    if (!res.usable()) continue;
    ++solved;
    const double viol = problem.maxFovViolation(U.data());
    EXPECT_LE(viol, 1e-4) << GetParam().algorithm << " trial " << trials;
    EXPECT_LE(testing::planImageExcess(prm.ocp, prm.camera_mount, x0, U),
              1e-3);  // 1e-4 in n, ≈ in s
    if (problem.minImageMargin(U.data()) < 0.02) ++active;
    const Eigen::VectorXd lo = problem.inputLower().replicate(problem.horizon(), 1);
    const Eigen::VectorXd hi = problem.inputUpper().replicate(problem.horizon(), 1);
    EXPECT_TRUE((U.array() >= lo.array() - 1e-9).all());
    EXPECT_TRUE((U.array() <= hi.array() + 1e-9).all());
  }
  EXPECT_GE(solved, 5) << GetParam().algorithm;
  EXPECT_GE(active, 3) << "the constraint was rarely active; the test would not catch a violation";
}

INSTANTIATE_TEST_SUITE_P(Algorithms, SolverFeasibility,
                         ::testing::Values(AlgoCase{"slsqp", "gauss_newton"},
                                           AlgoCase{"slsqp", "none"}),
                         [](const ::testing::TestParamInfo<AlgoCase>& i) {
                           return std::string(i.param.algorithm) + "_" + i.param.preconditioner;
                         });

TEST(Solver, SlsqpLowersTheCostFromTheWarmStart) {
  std::mt19937 rng(9);
  ControllerParams prm;
  OcpProblem problem(prm.ocp, prm.camera_mount);
  auto solver = makeSolver(prm.solver, problem);
  problem.setInitialState(randomState(rng, Vec2(0.2, 0.1)));
  Eigen::VectorXd U(problem.numVariables());
  for (int k = 0; k < problem.horizon(); ++k) U.segment<kNu>(kNu * k) << model::kGravity, 0, 0, 0;
  const double j0 = problem.cost(U.data(), nullptr);
  const SolveResult res = solver->solve(problem, U, false);
  ASSERT_TRUE(res.usable()) << res.message;
  EXPECT_LT(res.cost, 0.5 * j0);
  EXPECT_NEAR(res.cost, problem.cost(U.data(), nullptr), 1e-9 * j0);
}

TEST(Solver, BlocksOfOneIntervalAreTheUnblockedSolver) {
  // The move-blocking map with every block one interval long must be the identity, bit for bit
  // (the lockstep experiments with blocking off are unchanged by it).
  std::mt19937 rng(31);
  for (const char* pre : {"gauss_newton", "none"}) {
    ControllerParams unblocked;
    unblocked.solver.preconditioner = pre;
    unblocked.solver.move_blocks.clear();
    ControllerParams ones = unblocked;
    ones.solver.move_blocks.assign(static_cast<std::size_t>(ones.ocp.horizon), 1);
    OcpProblem problem(unblocked.ocp, unblocked.camera_mount);
    auto a = makeSolver(unblocked.solver, problem);
    auto b = makeSolver(ones.solver, problem);
    for (int trial = 0; trial < 4; ++trial) {
      problem.setInitialState(randomState(rng, Vec2(0.5, 0.2)));
      testing::randomTrajectoryReference(rng, unblocked.camera_mount, &problem);
      const Eigen::VectorXd U0 = testing::randomInputs(rng, problem.horizon(), 0.3);
      Eigen::VectorXd Ua = U0, Ub = U0;
      const bool warm = trial % 2 == 1;
      const SolveResult ra = a->solve(problem, Ua, warm);
      const SolveResult rb = b->solve(problem, Ub, warm);
      EXPECT_EQ(ra.evaluations, rb.evaluations) << pre << " trial " << trial;
      EXPECT_EQ(ra.status, rb.status);
      EXPECT_TRUE((Ua.array() == Ub.array()).all()) << pre << " trial " << trial;
    }
  }
}

class BlockedSolve : public ::testing::TestWithParam<const char*> {};

TEST_P(BlockedSolve, ChangesTheWarmStartBlockwiseAndIsStationaryAlongEachBlock) {
  // With no FOV row or bound active at the optimum, the blocked solution is a stationary point of
  // the cost restricted to U_warm + B δ: central differences of the cost (not the solver's own
  // gradient) along every block direction vanish, and the change to the warm start is constant
  // over each block.
  std::mt19937 rng(77);
  ControllerParams prm;
  prm.solver.algorithm = "slsqp";  // the NLopt solve, run to convergence
  prm.solver.preconditioner = GetParam();
  prm.solver.move_blocks = {1, 2, 3, 4, 10};
  prm.solver.maxeval = 500;
  prm.solver.ftol_rel = 1e-12;
  prm.solver.xtol_abs = 1e-10;
  OcpProblem problem(prm.ocp, prm.camera_mount);
  auto solver = makeSolver(prm.solver, problem);
  const std::vector<int>& blocks = prm.solver.move_blocks;
  int checked = 0;
  for (int trial = 0; trial < 8 && checked < 3; ++trial) {
    // A gentle gate reach: level, slow, 2.5–3.5 m from the landmark (reference 2 m), tag near the
    // image centre; the optimum stays clear of the bounds and the image edge.
    std::uniform_real_distribution<double> small(-0.2, 0.2), dist(2.5, 3.5);
    problem.setInitialState(model::packState(
        Vec3(small(rng), small(rng), small(rng)), model::fromEulerZyx(0.0, 0.0, small(rng)),
        model::bearingQuatFromImage(Vec2(small(rng), small(rng))), dist(rng)));
    ReferenceGenerator(prm.mission, prm.camera_mount)
        .generate(0.0, problem.horizon(), problem.dt(), &problem.reference());
    problem.referenceChanged();
    const Eigen::VectorXd U0 = testing::randomInputs(rng, problem.horizon(), 0.1);
    Eigen::VectorXd U = U0;
    const SolveResult res = solver->solve(problem, U, true);
    if (!res.usable() || problem.minImageMargin(U.data()) < 0.05) continue;
    const Eigen::VectorXd lo = problem.inputLower().replicate(problem.horizon(), 1);
    const Eigen::VectorXd hi = problem.inputUpper().replicate(problem.horizon(), 1);
    if (((U - lo).minCoeff() < 1e-3) || ((hi - U).minCoeff() < 1e-3)) continue;  // bound active
    ++checked;
    Eigen::VectorXd g0(problem.numVariables());
    problem.cost(U0.data(), g0.data());
    int k0 = 0;
    for (int len : blocks) {
      for (int i = 0; i < kNu; ++i) {
        const double change = U[kNu * k0 + i] - U0[kNu * k0 + i];
        Eigen::VectorXd d = Eigen::VectorXd::Zero(problem.numVariables());
        double slope0 = 0.0;
        for (int k = k0; k < k0 + len; ++k) {
          EXPECT_NEAR(U[kNu * k + i] - U0[kNu * k + i], change, 1e-12) << "block at " << k0;
          d[kNu * k + i] = 1.0;
          slope0 += g0[kNu * k + i];
        }
        const double h = 1e-5;
        const Eigen::VectorXd up = U + h * d, down = U - h * d;
        const double slope =
            (problem.cost(up.data(), nullptr) - problem.cost(down.data(), nullptr)) / (2 * h);
        EXPECT_LT(std::abs(slope), 1e-3 * std::abs(slope0) + 1e-6)
            << GetParam() << " block at " << k0 << " input " << i << ": slope " << slope
            << " (at the warm start " << slope0 << ")";
      }
      k0 += len;
    }
  }
  EXPECT_GE(checked, 2) << "too few unconstrained optima to check";
}

INSTANTIATE_TEST_SUITE_P(Preconditioners, BlockedSolve, ::testing::Values("gauss_newton", "none"));

// Test hook through the OcpSolver interface: the real NLopt solver until told to fail.
class SwitchableSolver : public OcpSolver {
 public:
  SwitchableSolver(const SolverParams& p, const OcpProblem& problem)
      : inner_(makeSolver(p, problem)) {}
  std::string name() const override { return "switchable"; }
  SolveResult solve(OcpProblem& problem, Eigen::VectorXd& U, bool warm) override {
    if (!fail) return inner_->solve(problem, U, warm);
    U.setConstant(std::numeric_limits<double>::quiet_NaN());  // garbage must not leak out
    SolveResult r;
    r.status = SolveStatus::kFailedShifted;
    r.message = "forced";
    return r;
  }
  bool fail = false;

 private:
  std::unique_ptr<OcpSolver> inner_;
};

TEST(MpcController, FailedSolveFallsBackToShiftedPreviousPlan) {
  ControllerParams prm;
  prm.solver.penalty_fallback = false;  // the shifted plan: the last resort, after the penalty
  std::mt19937 rng(1);
  const State x0 = randomState(rng, Vec2(0.1, 0.0));
  const OcpProblem dims(prm.ocp, prm.camera_mount);
  auto solver = std::make_unique<SwitchableSolver>(prm.solver, dims);
  SwitchableSolver* hook = solver.get();
  MpcController mpc(prm, std::move(solver));
  const Plan first = mpc.solve(x0, Vec3::Zero(), 1000000, 0.0);
  ASSERT_FALSE(first.fallback);
  EXPECT_EQ(mpc.failures(), 0);

  hook->fail = true;
  const std::int64_t later = first.estimate_utime + 2 * 50000;  // two intervals later
  const Plan& p = mpc.solve(x0, Vec3::Zero(), later, 0.1);
  EXPECT_TRUE(p.fallback);
  EXPECT_EQ(p.status, SolveStatus::kFailedShifted);
  EXPECT_EQ(mpc.failures(), 1);
  EXPECT_EQ(p.estimate_utime, later);
  for (int k = 0; k < p.horizon; ++k) {
    const int j = std::min(k + 2, first.horizon - 1);  // last input repeated past the end
    EXPECT_LT((p.u[k] - first.u[j]).norm(), 1e-12) << k;
  }
  // A fractional shift interpolates between neighbouring inputs.
  Eigen::VectorXd U(kNu * first.horizon);
  MpcController::shiftInputs(first, first.estimate_utime + 25000, &U);
  EXPECT_LT((U.segment<kNu>(0) - 0.5 * (first.u[0] + first.u[1])).norm(), 1e-12);

  // The first solve of a controller whose solver fails falls back to hover.
  auto solver2 = std::make_unique<SwitchableSolver>(prm.solver, dims);
  solver2->fail = true;
  MpcController cold(prm, std::move(solver2));
  const Plan& h = cold.solve(x0, Vec3::Zero(), 1000000, 0.0);
  EXPECT_TRUE(h.fallback);
  for (int k = 0; k < h.horizon; ++k) EXPECT_DOUBLE_EQ(h.u[k][0], model::kGravity);
}

TEST(MpcController, NanEstimateMakesNloptFailAndKeepsShiftedPlan) {
  ControllerParams prm;
  std::mt19937 rng(4);
  const State x0 = randomState(rng, Vec2(0.1, 0.0));
  MpcController mpc(prm);
  const Plan good = mpc.solve(x0, Vec3::Zero(), 1000000, 0.0);
  ASSERT_FALSE(good.fallback);
  State bad = x0;
  bad[model::kIdxD] = std::numeric_limits<double>::quiet_NaN();
  const Plan& p = mpc.solve(bad, Vec3::Zero(), 1050000, 0.05);
  EXPECT_TRUE(p.fallback);
  EXPECT_EQ(p.status, SolveStatus::kFailedShifted);
  EXPECT_EQ(mpc.failures(), 1);
  for (int k = 0; k + 1 < p.horizon; ++k) {
    EXPECT_LT((p.u[k] - good.u[k + 1]).norm(), 1e-12);  // shifted by exactly one interval
  }
  // And it recovers on the next good estimate.
  const Plan& p3 = mpc.solve(x0, Vec3::Zero(), 1100000, 0.1);
  EXPECT_FALSE(p3.fallback);
  EXPECT_EQ(mpc.failures(), 1);
}

TEST(MpcController, MaxevalOneStillReturnsAUsableBoundedPlan) {
  ControllerParams prm;
  prm.solver.maxeval = 1;
  prm.solver.cold_maxeval = 1;
  std::mt19937 rng(8);
  MpcController mpc(prm);
  const Plan& p = mpc.solve(randomState(rng, Vec2(0.0, 0.0)), Vec3::Zero(), 1000000, 0.0);
  EXPECT_EQ(p.evaluations, 1);
  for (int k = 0; k < p.horizon; ++k) EXPECT_TRUE(p.u[k].allFinite());
}

TEST(SolveStatus, EachOutcomeIsPublishedAsItsPlanMessageConstant) {
  // The library's statuses and the MPC_PLAN contract's constants, paired independently of the
  // node's mapping table.
  const std::pair<SolveStatus, std::int32_t> pairs[] = {
      {SolveStatus::kOk, mpc_plan_t::STATUS_OK},
      {SolveStatus::kMaxEval, mpc_plan_t::STATUS_MAXEVAL},
      {SolveStatus::kRoundoff, mpc_plan_t::STATUS_ROUNDOFF},
      {SolveStatus::kFailedShifted, mpc_plan_t::STATUS_FAILED_SHIFTED},
      {SolveStatus::kInfeasible, mpc_plan_t::STATUS_INFEASIBLE},
      {SolveStatus::kPenalty, mpc_plan_t::STATUS_PENALTY},
  };
  for (const auto& p : pairs) {
    Plan plan;
    plan.horizon = 2;
    plan.status = p.first;
    mpc_plan_t msg;
    ControllerNode::toPlanMessage(plan, 1000, {}, &msg);
    EXPECT_EQ(msg.status, p.second);
  }
}

}  // namespace
}  // namespace pcvpc::controller
