// The real-time iteration (rti_solver.hpp) and its dense QP (dense_qp.hpp): the QP against KKT
// conditions and NLopt's SLSQP on random strictly convex QPs; the RTI step against a fully
// converged SLSQP solve of the same OCP, its FOV rows, its parametric (δx_0) feedback against
// finite differences, and the controller's prepare/feedback split.
#include <gtest/gtest.h>
#include <nlopt.hpp>

#include <cmath>
#include <random>

#include "pcvpc/controller/dense_qp.hpp"
#include "pcvpc/controller/mpc_controller.hpp"
#include "pcvpc/controller/ocp_solver.hpp"
#include "pcvpc/controller/rti_solver.hpp"
#include "pcvpc/model/bearing.hpp"
#include "test_problems.hpp"

namespace pcvpc::controller {
namespace {

// ---- the QP ------------------------------------------------------------------------------

struct RandomQp {
  Eigen::MatrixXd H, A;
  Eigen::VectorXd f, b;
};

// Strictly convex: H = M Mᵀ + 0.1 I. Feasible: b = A x_f + slack ≥ A x_f for a random x_f, so
// some rows bind at the minimiser and others do not.
RandomQp randomQp(std::mt19937& rng, int n, int m) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> slack(0.0, 1.0);
  RandomQp q;
  const Eigen::MatrixXd M = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return g(rng); });
  q.H = M * M.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
  q.f = Eigen::VectorXd::NullaryExpr(n, [&] { return 5.0 * g(rng); });
  q.A = Eigen::MatrixXd::NullaryExpr(m, n, [&] { return g(rng); });
  const Eigen::VectorXd xf = Eigen::VectorXd::NullaryExpr(n, [&] { return g(rng); });
  q.b = q.A * xf + Eigen::VectorXd::NullaryExpr(m, [&] { return slack(rng); });
  return q;
}

// KKT residuals: stationarity ‖H x + f + Aᵀ λ‖∞, primal max(A x − b), dual min λ,
// complementarity max |λ_i (b − A x)_i|.
struct Kkt {
  double stationarity, primal, dual, complementarity;
};
Kkt kktOf(const RandomQp& q, const Eigen::VectorXd& x, const Eigen::VectorXd& lambda) {
  const Eigen::VectorXd s = q.b - q.A * x;
  return {(q.H * x + q.f + q.A.transpose() * lambda).lpNorm<Eigen::Infinity>(), (-s).maxCoeff(),
          lambda.minCoeff(), lambda.cwiseProduct(s).cwiseAbs().maxCoeff()};
}

// The oracle: NLopt SLSQP on the same QP, tight tolerances.
Eigen::VectorXd slsqpQp(const RandomQp& q) {
  const int n = static_cast<int>(q.f.size());
  nlopt::opt opt(nlopt::LD_SLSQP, static_cast<unsigned>(n));
  struct Data {
    const RandomQp* q;
  } data{&q};
  opt.set_min_objective(
      [](unsigned nn, const double* x, double* grad, void* d) {
        const RandomQp& qq = *static_cast<Data*>(d)->q;
        const Eigen::Map<const Eigen::VectorXd> xv(x, nn);
        const Eigen::VectorXd hx = qq.H * xv;
        if (grad) Eigen::Map<Eigen::VectorXd>(grad, nn) = hx + qq.f;
        return 0.5 * xv.dot(hx) + qq.f.dot(xv);
      },
      &data);
  std::vector<double> tol(static_cast<std::size_t>(q.b.size()), 1e-10);
  opt.add_inequality_mconstraint(
      [](unsigned m, double* c, unsigned nn, const double* x, double* grad, void* d) {
        const RandomQp& qq = *static_cast<Data*>(d)->q;
        const Eigen::Map<const Eigen::VectorXd> xv(x, nn);
        Eigen::Map<Eigen::VectorXd>(c, m) = qq.A * xv - qq.b;
        if (grad) {
          Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
              grad, m, nn) = qq.A;
        }
      },
      &data, tol);
  opt.set_ftol_rel(1e-14);
  opt.set_xtol_abs(1e-12);
  opt.set_maxeval(2000);
  std::vector<double> x(static_cast<std::size_t>(n), 0.0);
  double f = 0;
  try {
    opt.optimize(x, f);
  } catch (const nlopt::roundoff_limited&) {
  }
  return Eigen::Map<Eigen::VectorXd>(x.data(), n);
}

TEST(DenseQp, MeetsKktAndAgreesWithSlsqpOnRandomConvexQps) {
  std::mt19937 rng(7);
  DenseQp qp(40);
  int with_active = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 5 + trial % 36;
    const int m = 2 * n + trial % 7;
    const RandomQp q = randomQp(rng, n, m);
    ASSERT_TRUE(qp.setHessian(q.H));
    Eigen::VectorXd x, lambda;
    const QpResult r = qp.solve(q.f, q.A, q.b, &x, &lambda);
    ASSERT_EQ(r.status, QpStatus::kOptimal) << "trial " << trial;
    const Kkt k = kktOf(q, x, lambda);
    const double scale = 1.0 + q.f.lpNorm<Eigen::Infinity>();
    EXPECT_LT(k.stationarity, 1e-8 * scale) << "trial " << trial;
    EXPECT_LT(k.primal, 1e-8) << "trial " << trial;
    EXPECT_GE(k.dual, 0.0) << "trial " << trial;
    EXPECT_LT(k.complementarity, 1e-7 * scale) << "trial " << trial;
    with_active += r.active > 0 ? 1 : 0;
    const Eigen::VectorXd xs = slsqpQp(q);
    const double fs = 0.5 * xs.dot(q.H * xs) + q.f.dot(xs);
    // SLSQP stops a little short on the larger instances: never better than the KKT point,
    // close to it.
    EXPECT_LE(r.objective, fs + 1e-9 * (1.0 + std::abs(fs))) << "trial " << trial;
    EXPECT_NEAR(r.objective, fs, 1e-4 * (1.0 + std::abs(fs))) << "trial " << trial;
    EXPECT_LT((x - xs).lpNorm<Eigen::Infinity>(), 5e-3 * (1.0 + xs.norm())) << "trial " << trial;
  }
  EXPECT_GT(with_active, 30);  // the rows mattered
}

TEST(DenseQp, ReportsInfeasibleAndInvalidWithoutNaN) {
  DenseQp qp(3);
  ASSERT_TRUE(qp.setHessian(Eigen::Matrix3d::Identity()));
  // x_0 ≤ 0 and x_0 ≥ 1: no common point.
  Eigen::MatrixXd A(2, 3);
  A << 1, 0, 0, -1, 0, 0;
  Eigen::VectorXd b(2);
  b << 0, -1;
  Eigen::VectorXd x = Eigen::VectorXd::Constant(3, 7.0);
  const Eigen::VectorXd f = Eigen::Vector3d(1, 2, 3);
  EXPECT_EQ(qp.solve(f, A, b, &x).status, QpStatus::kInfeasible);
  EXPECT_TRUE(x.allFinite());
  EXPECT_EQ(x, Eigen::VectorXd::Constant(3, 7.0));  // untouched
  // Non-finite data.
  Eigen::VectorXd fn = f;
  fn[1] = std::nan("");
  EXPECT_EQ(qp.solve(fn, A.topRows(1), b.head(1), &x).status, QpStatus::kInvalidInput);
  Eigen::MatrixXd An = A;
  An(0, 2) = HUGE_VAL;
  EXPECT_EQ(qp.solve(f, An, b, &x).status, QpStatus::kInvalidInput);
  // Indefinite or non-finite Hessian.
  EXPECT_FALSE(qp.setHessian(Eigen::Vector3d(1, -1, 1).asDiagonal().toDenseMatrix()));
  EXPECT_EQ(qp.solve(f, A.topRows(1), b.head(1), &x).status, QpStatus::kInvalidInput);
}

TEST(DenseQp, SolvesDegenerateRowsToKkt) {
  // Duplicated rows and a row that is a combination of two others, all binding at the optimum:
  // linearly dependent active normals (the dual step drops or skips them).
  DenseQp qp(3);
  RandomQp q;
  q.H = Eigen::Matrix3d::Identity();
  q.f = Eigen::Vector3d(-4, -4, -4);  // unconstrained minimiser (4, 4, 4)
  q.A.resize(5, 3);
  q.A << 1, 0, 0,  //
      1, 0, 0,     //
      0, 1, 0,     //
      1, 1, 0,     //
      0, 0, 1;
  q.b.resize(5);
  q.b << 1, 1, 1, 2, 10;
  ASSERT_TRUE(qp.setHessian(q.H));
  Eigen::VectorXd x, lambda;
  const QpResult r = qp.solve(q.f, q.A, q.b, &x, &lambda);
  ASSERT_EQ(r.status, QpStatus::kOptimal);
  EXPECT_NEAR((x - Eigen::Vector3d(1, 1, 4)).norm(), 0.0, 1e-9);
  const Kkt k = kktOf(q, x, lambda);
  EXPECT_LT(k.stationarity, 1e-9);
  EXPECT_GE(k.dual, 0.0);
  EXPECT_LT(k.complementarity, 1e-9);
}

// ---- the RTI step on the OCP ---------------------------------------------------------------

// A tracking problem of the quarter circle at 6 m/s from a random state inside the image.
struct OcpCase {
  ControllerParams prm;
  std::unique_ptr<OcpProblem> problem;
  Eigen::VectorXd hover;
};

OcpCase makeCase(std::mt19937& rng) {
  OcpCase c;
  c.problem = std::make_unique<OcpProblem>(c.prm.ocp, c.prm.camera_mount);
  std::uniform_real_distribution<double> s(-0.4, 0.4);
  c.problem->setInitialState(testing::randomState(rng, Vec2(s(rng), 0.5 * s(rng))));
  c.problem->setInitialRate(Vec3(0.2 * s(rng), 0.2 * s(rng), 0.1));
  testing::randomTrajectoryReference(rng, c.prm.camera_mount, c.problem.get());
  c.hover = testing::hoverInputs(c.problem->horizon());
  return c;
}

// Fully converged SLSQP from U (every row, maxeval 500, tight tolerances).
SolveResult converge(OcpCase& c, Eigen::VectorXd* U) {
  SolverParams sp = c.prm.solver;
  sp.maxeval = 500;
  sp.cold_maxeval = 500;
  sp.ftol_rel = 1e-13;
  sp.xtol_abs = 1e-11;
  sp.screen_fov_margin = -1.0;
  sp.screen_bound_fraction = -1.0;
  NloptOcpSolver s(NloptOcpSolver::Algorithm::kSlsqp, sp, c.problem->numVariables(),
                   c.problem->numFovConstraints());
  return s.solve(*c.problem, *U, false);
}

TEST(RtiSolver, StepFromTheConvergedPlanStaysConverged) {
  std::mt19937 rng(11);
  int checked = 0;
  for (int trial = 0; trial < 8 && checked < 4; ++trial) {
    OcpCase c = makeCase(rng);
    Eigen::VectorXd U = c.hover;
    const SolveResult conv = converge(c, &U);
    if (!conv.usable() || c.problem->maxFovViolation(U.data()) > 1e-6) continue;
    const double j_conv = c.problem->cost(U.data(), nullptr);
    RtiOcpSolver rti(c.prm.solver, c.problem->numVariables(), c.problem->numFovConstraints());
    Eigen::VectorXd Ur = U;
    const SolveResult r = rti.solve(*c.problem, Ur, true);
    ASSERT_TRUE(r.usable()) << r.message;
    const double j = c.problem->cost(Ur.data(), nullptr);
    EXPECT_LT(std::abs(j - j_conv) / j_conv, 1e-4) << "trial " << trial;
    EXPECT_LT((Ur - U).lpNorm<Eigen::Infinity>(), 5e-3) << "trial " << trial;
    EXPECT_LE(c.problem->maxFovViolation(Ur.data()), c.prm.solver.fov_tolerance);
    ++checked;
  }
  EXPECT_GE(checked, 3);
}

TEST(RtiSolver, RepeatedStepsConvergeToTheSlsqpOptimum) {
  std::mt19937 rng(5);
  int checked = 0;
  for (int trial = 0; trial < 10 && checked < 4; ++trial) {
    OcpCase c = makeCase(rng);
    Eigen::VectorXd Uc = c.hover;
    if (!converge(c, &Uc).usable() || c.problem->maxFovViolation(Uc.data()) > 1e-6) continue;
    const double j_conv = c.problem->cost(Uc.data(), nullptr);
    RtiOcpSolver rti(c.prm.solver, c.problem->numVariables(), c.problem->numFovConstraints());
    // From the converged plan perturbed within the move-blocked subspace U = Uc + B δ (the
    // subspace every step moves in), as far as it stays inside the FOV (a shifted previous plan
    // does) and costs ≥ 2 % more, full Gauss–Newton steps.
    std::normal_distribution<double> g(0.0, 1.0);
    const MoveBlocks blocks(c.prm.solver.move_blocks, c.problem->horizon());
    const Eigen::VectorXd d =
        Eigen::VectorXd::NullaryExpr(kNu * blocks.count(), [&] { return g(rng); });
    Eigen::VectorXd U = Uc;
    double j0 = j_conv;
    bool found = false;
    for (double scale : {1.2, 0.8, 0.5, 0.3, 0.2}) {
      blocks.expand(Uc, scale * d, &U);
      for (int k = 0; k < c.problem->horizon(); ++k) {
        U.segment<kNu>(kNu * k) = U.segment<kNu>(kNu * k)
                                      .cwiseMax(c.problem->inputLower())
                                      .cwiseMin(c.problem->inputUpper());
      }
      j0 = c.problem->cost(U.data(), nullptr);
      if (c.problem->maxFovViolation(U.data()) <= 0.0 && (j0 - j_conv) / j_conv > 0.02) {
        found = true;
        break;
      }
    }
    if (!found) continue;
    for (int it = 0; it < 10; ++it) ASSERT_TRUE(rti.solve(*c.problem, U, true).usable());
    const double j = c.problem->cost(U.data(), nullptr);
    EXPECT_LT((j - j_conv) / j_conv, 0.01) << "trial " << trial << " from " << j0;
    EXPECT_LE(c.problem->maxFovViolation(U.data()), c.prm.solver.fov_tolerance);
    ++checked;
  }
  EXPECT_GE(checked, 3);
}

TEST(RtiSolver, PlanMeetsTheFovRowsOrFails) {
  // References that pull the landmark out of the image from near its edge (solver_test's
  // feasibility case), solved to convergence; then a new estimate (x_0 moved as by 10 ms of
  // flight plus estimate noise) and one RTI step from that plan, as in the loop: the FOV rows
  // bind, and after the nonlinear rollout the plan meets every row to fov_tolerance, or the step
  // reports a failure.
  std::mt19937 rng(2024);
  ControllerParams prm;
  prm.ocp.perception_objective = false;
  OcpCase c;
  c.prm = prm;
  c.problem = std::make_unique<OcpProblem>(prm.ocp, prm.camera_mount);
  OcpProblem& problem = *c.problem;
  RtiOcpSolver rti(prm.solver, problem.numVariables(), problem.numFovConstraints());
  std::normal_distribution<double> noise(0.0, 1.0);
  int usable = 0, binding = 0, tried = 0, short_of_feasible = 0;
  for (int trial = 0; trial < 48; ++trial) {
    const double side = trial % 2 ? 1.0 : -1.0;
    const auto [x0, yaw0] = testing::edgeStart(rng, side);
    problem.setInitialState(x0);
    testing::pullLandmarkOut(&problem, yaw0, side);
    Eigen::VectorXd U = testing::hoverInputs(problem.horizon());
    if (!converge(c, &U).usable() || problem.maxFovViolation(U.data()) > 1e-6) continue;
    for (int it = 0; it < 3; ++it) {
      State x = problem.initialState();
      x.segment<3>(model::kIdxV) += 0.05 * Vec3(noise(rng), noise(rng), noise(rng));
      x.segment<4>(model::kIdxQcl) += 0.003 * model::Vec4::NullaryExpr([&] { return noise(rng); });
      x.segment<4>(model::kIdxQcl).normalize();
      problem.setInitialState(x);
      ++tried;
      const SolveResult r = rti.solve(problem, U, true);
      if (!r.usable()) continue;
      ++usable;
      binding += rti.lastStats().active_rows > 0 ? 1 : 0;
      const double viol = problem.maxFovViolation(U.data());
      if (viol <= prm.solver.fov_tolerance) {
        EXPECT_LE(testing::planImageExcess(prm.ocp, prm.camera_mount, x, U), 0.01);
        continue;
      }
      // Over the tolerance: MpcController falls back (penalty solve, shifted plan). That is
      // right only where no plan from this state meets the rows (the noise put node 1 out of
      // reach); where the converged SLSQP solve from here does meet them, the step must too.
      Eigen::VectorXd Uo = U;
      converge(c, &Uo);
      if (problem.maxFovViolation(Uo.data()) <= prm.solver.fov_tolerance) {
        ++short_of_feasible;
        ADD_FAILURE() << "trial " << trial << " step " << it << ": " << viol
                      << " over the FOV rows where the converged solve meets them";
      }
      U = Uo;
    }
  }
  EXPECT_EQ(short_of_feasible, 0) << short_of_feasible << " of " << usable;
  EXPECT_GT(tried, 20);
  std::cout << tried << " steps tried, " << usable << " usable, " << binding << " binding\n";
  EXPECT_GT(usable, tried * 3 / 4);
  EXPECT_GT(binding, usable / 2);  // the rows did constrain the steps
}

// A problem whose reference is U's own rollout (u* = U, no perception term): every residual
// vanishes at U, so the Gauss–Newton model is exact to second order there and the cross term
// ∂²J/∂U∂p must equal the finite difference of the exact gradient.
OcpCase zeroResidualCase(std::mt19937& rng) {
  OcpCase c;
  c.prm.ocp.perception_objective = false;
  c.problem = std::make_unique<OcpProblem>(c.prm.ocp, c.prm.camera_mount);
  OcpProblem& p = *c.problem;
  p.setInitialState(testing::randomState(rng, Vec2(0.1, 0.05)));
  p.setInitialRate(Vec3(0.1, -0.2, 0.1));
  c.hover = testing::randomInputs(rng, p.horizon(), 0.2);
  HorizonReference& ref = p.reference();
  for (int k = 0; k <= p.horizon(); ++k) ref.s_star[k].setZero();
  p.referenceChanged();
  p.rollout(c.hover.data(), false);
  const CostWeights& w = c.prm.ocp.weights;
  for (int k = 1; k <= p.horizon(); ++k) {
    const State x = p.state(k);
    OcpProblem::Residual r;
    p.stateResidual(k, x, &r, nullptr);  // with s* = 0: the virtual image, weighted
    const double wk = k == p.horizon() ? std::sqrt(w.terminal_scale) : 1.0;
    const Vec2 scale = wk * x[model::kIdxD] * w.q_s.cwiseSqrt();
    ref.s_star[k] = r.head<2>().cwiseQuotient(scale);
    ref.d_star[k] = x[model::kIdxD];
    ref.v_star[k] = x.segment<3>(model::kIdxV);
    ref.q_star[k] = model::fromWxyz(model::Vec4(x.segment<4>(model::kIdxQwb))).normalized();
  }
  for (int k = 0; k < p.horizon(); ++k) ref.u_star[k] = c.hover.segment<kNu>(kNu * k);
  p.referenceChanged();
  return c;
}

TEST(RtiSolver, ParameterDerivativesMatchFiniteDifferences) {
  // ∂g_fov/∂p and the Gauss–Newton cross term against central differences (the distance
  // scaling of Q_s must be the default for zeroResidualCase), then the feedback with a perturbed
  // x_0 against a fresh preparation + feedback at that x_0: equal to first order.
  ASSERT_EQ(ControllerParams().ocp.weights.q_s_scaling, "distance");
  std::mt19937 rng(3);
  OcpCase c = zeroResidualCase(rng);
  OcpProblem& p = *c.problem;
  const Eigen::VectorXd U = c.hover;
  ASSERT_LT(p.cost(U.data(), nullptr), 1e-20);
  ASSERT_LT(p.maxFovViolation(U.data()), -0.05);  // rows inactive near U
  const State x0 = p.initialState();
  const Vec3 w0 = p.initialRate();
  Eigen::MatrixXd cross, fov;
  p.parameterSensitivities(U.data(), &cross, &fov);
  const int nv = p.numVariables();
  Eigen::VectorXd gp(p.numFovConstraints()), gm(p.numFovConstraints()), jp(nv), jm(nv);
  for (int i = 0; i < kNumParams; ++i) {
    const double h = 1e-6;
    State xp = x0, xm = x0;
    Vec3 wp = w0, wm = w0;
    if (i < kNx) {
      xp[i] += h;
      xm[i] -= h;
    } else {
      wp[i - kNx] += h;
      wm[i - kNx] -= h;
    }
    p.setInitialState(xp);
    p.setInitialRate(wp);
    p.fovConstraints(U.data(), gp.data(), nullptr);
    p.cost(U.data(), jp.data());
    p.setInitialState(xm);
    p.setInitialRate(wm);
    p.fovConstraints(U.data(), gm.data(), nullptr);
    p.cost(U.data(), jm.data());
    const Eigen::VectorXd fd = (gp - gm) / (2 * h);
    EXPECT_LT((fd - fov.col(i)).lpNorm<Eigen::Infinity>(), 1e-6 * (1.0 + fd.norm())) << i;
    const Eigen::VectorXd fdj = (jp - jm) / (2 * h);
    EXPECT_LT((fdj - cross.col(i)).norm(), 1e-5 * (1.0 + fdj.norm())) << i;
  }
  p.setInitialState(x0);
  p.setInitialRate(w0);
  RtiOcpSolver rti(c.prm.solver, nv, p.numFovConstraints());
  std::normal_distribution<double> g(0.0, 1.0);
  State dx = State::NullaryExpr([&] { return g(rng); });
  dx.segment<4>(model::kIdxQwb) *= 0.02;
  dx.segment<4>(model::kIdxQcl) *= 0.02;
  dx.segment<3>(model::kIdxV) *= 0.2;
  dx[model::kIdxD] *= 0.1;
  const Vec3 dw(0.2, -0.1, 0.1);
  double prev_ratio = 1e9;
  for (double eps : {0.1, 0.025}) {
    ASSERT_TRUE(rti.prepare(p, U));  // at x0
    p.setInitialState(x0 + eps * dx);
    p.setInitialRate(w0 + eps * dw);
    Eigen::VectorXd Ufb = U;
    ASSERT_TRUE(rti.feedback(p, Ufb).usable());
    Eigen::VectorXd Ufresh = U;
    ASSERT_TRUE(rti.prepare(p, U));  // at x0 + ε dx
    ASSERT_TRUE(rti.feedback(p, Ufresh).usable());
    p.setInitialState(x0);
    p.setInitialRate(w0);
    const double change = (Ufresh - U).norm();            // first order in ε
    const double ratio = (Ufb - Ufresh).norm() / change;  // so this is O(ε)
    EXPECT_GT(change, 1e-3) << "eps " << eps;
    EXPECT_LT(ratio, 0.1) << "eps " << eps;
    EXPECT_LT(ratio, 0.5 * prev_ratio) << "eps " << eps;
    prev_ratio = ratio;
  }
}

TEST(RtiSolver, HessianSweepFovRowsEqualFovConstraints) {
  // The preparation takes the FOV values and Jacobian from the Gauss–Newton Hessian's sweep.
  std::mt19937 rng(21);
  OcpCase c = makeCase(rng);
  OcpProblem& p = *c.problem;
  const Eigen::VectorXd U = testing::randomInputs(rng, p.horizon(), 0.5);
  const int m = p.numFovConstraints(), nv = p.numVariables();
  Eigen::VectorXd g1(m), g2(m);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> j1(m, nv), j2(m, nv);
  j2.setConstant(std::nan(""));
  Eigen::MatrixXd H;
  p.fovConstraints(U.data(), g1.data(), j1.data());
  p.gaussNewtonHessian(U.data(), &H, g2.data(), j2.data());
  EXPECT_EQ(g1, g2);
  EXPECT_EQ(j1, j2);
  EXPECT_GT(j1.cwiseAbs().maxCoeff(), 0.0);
}

TEST(RtiSolver, ControllerFeedbackOnAPreparationAndNonFiniteEstimate) {
  // MpcController: a solve after prepare() for its start runs only the feedback; a solve with a
  // non-finite estimate fails clearly (shifted plan, status set), never NaN.
  ControllerParams prm;
  prm.solver.algorithm = "rti";
  prm.mission.type = "trajectory";
  prm.mission.speed_mps = 6.0;
  MpcController mpc(prm);
  EXPECT_EQ(mpc.solver().name(), "rti");
  std::mt19937 rng(9);
  const State x = testing::randomState(rng, Vec2(0.1, 0.05));
  const Plan& first = mpc.solve(x, Vec3::Zero(), 1000000, 0.0);  // cold: SLSQP
  ASSERT_TRUE(first.valid);
  EXPECT_TRUE(first.cold_start);
  EXPECT_FALSE(first.prepared_ahead);
  const std::int64_t next = 1010000;
  Vec3 w = first.omega0;
  const State xp = mpc.predictAlongPlan(mpc.plan(), next, &w);
  ASSERT_TRUE(mpc.prepare(next, 0.01));
  const Plan& second = mpc.solve(xp, w, next, 0.01);
  EXPECT_TRUE(second.prepared_ahead);
  EXPECT_FALSE(second.fallback) << second.message;
  EXPECT_GT(second.prepare_ms, 0.0);
  // Not prepared for this start: prepares itself.
  const Plan& third = mpc.solve(xp, w, next + 50000, 0.06);
  EXPECT_FALSE(third.prepared_ahead);
  EXPECT_FALSE(third.fallback) << third.message;
  State bad = xp;
  bad[model::kIdxD] = std::nan("");
  ASSERT_TRUE(mpc.prepare(next + 60000, 0.07));
  const Plan& fourth = mpc.solve(bad, w, next + 60000, 0.07);
  EXPECT_TRUE(fourth.fallback);
  EXPECT_EQ(fourth.status, SolveStatus::kFailedShifted);
  for (int k = 0; k < fourth.horizon; ++k) EXPECT_TRUE(fourth.u[k].allFinite());
}

}  // namespace
}  // namespace pcvpc::controller
