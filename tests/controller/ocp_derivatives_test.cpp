// Exact OCP derivatives (adjoint cost gradient, forward-sensitivity FOV Jacobian, Gauss–Newton
// Hessian) against central finite differences of the rollout through PcvpcModel::step.
#include <gtest/gtest.h>

#include <random>

#include "pcvpc/controller/ocp.hpp"
#include "test_problems.hpp"

namespace pcvpc::controller {
namespace {

using testing::randomInputs;
using testing::randomState;
using testing::randomTrajectoryReference;
using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr double kRelTol = 1e-5;

// Central difference step for input i (thrust is ~10, rates ~1).
double stepFor(double u) { return 1e-6 * std::max(1.0, std::abs(u)); }

Eigen::VectorXd fdCostGradient(OcpProblem& p, Eigen::VectorXd U) {
  Eigen::VectorXd g(U.size());
  for (int i = 0; i < U.size(); ++i) {
    const double h = stepFor(U[i]);
    const double u0 = U[i];
    U[i] = u0 + h;
    const double jp = p.cost(U.data(), nullptr);
    U[i] = u0 - h;
    const double jm = p.cost(U.data(), nullptr);
    U[i] = u0;
    g[i] = (jp - jm) / (2 * h);
  }
  return g;
}

RowMajor fdFovJacobian(OcpProblem& p, Eigen::VectorXd U) {
  const int m = p.numFovConstraints();
  RowMajor J(m, U.size());
  Eigen::VectorXd gp(m), gm(m);
  for (int i = 0; i < U.size(); ++i) {
    const double h = stepFor(U[i]);
    const double u0 = U[i];
    U[i] = u0 + h;
    p.fovConstraints(U.data(), gp.data(), nullptr);
    U[i] = u0 - h;
    p.fovConstraints(U.data(), gm.data(), nullptr);
    U[i] = u0;
    J.col(i) = (gp - gm) / (2 * h);
  }
  return J;
}

// Stacked residuals of the whole horizon (state residuals of nodes 1..N, input residuals).
Eigen::VectorXd stackedResiduals(OcpProblem& p, const Eigen::VectorXd& U, const OcpParams& prm) {
  const int N = p.horizon();
  Eigen::VectorXd r(kNumResiduals * N + kNu * N);
  p.rollout(U.data(), false);
  OcpProblem::Residual rk;
  for (int k = 1; k <= N; ++k) {
    p.stateResidual(k, p.state(k), &rk, nullptr);
    r.segment<kNumResiduals>(kNumResiduals * (k - 1)) = rk;
  }
  Input sr;
  sr << std::sqrt(prm.weights.r_thrust_s4_per_m2), prm.weights.r_omega_s2_per_rad2.cwiseSqrt();
  for (int k = 0; k < N; ++k) {
    r.segment<kNu>(kNumResiduals * N + kNu * k) =
        sr.cwiseProduct(U.segment<kNu>(kNu * k) - p.reference().u_star[k]);
  }
  return r;
}

struct Case {
  const char* name;
  Vec2 s;  // initial real-camera image coordinates
  std::string scaling;
  bool perception;
  Vec3 rate_lag_s;              // OcpParams::rate_lag_s; the initial rate is kInitialRate
  bool landmark_frame = false;  // the landmark-frame visual objective (setLandmarkFrame)
};

/// A landmark frame as an estimate would give it for the state x0: q_wl = q_wb q_bc q_ct with the
/// tag seen nearly face-on (q_ct within ±0.35 rad of identity), so the bearing in L points ahead.
Quat landmarkFrameNear(std::mt19937& rng, const State& x0, const model::CameraMount& mount) {
  std::uniform_real_distribution<double> a(-0.2, 0.2);
  const Quat q_ct = model::quatExp(Vec3(a(rng), a(rng), a(rng)));
  const Quat q_wb = model::fromWxyz(model::Vec4(x0.segment<4>(model::kIdxQwb)));
  return (q_wb * mount.q_bc * q_ct).normalized();
}

// The body rate at x_0 where the rate-loop lag starts [rad/s].
const Vec3 kInitialRate(0.4, -0.7, 0.2);
void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

class OcpDerivatives : public ::testing::TestWithParam<Case> {};

TEST_P(OcpDerivatives, CostGradientMatchesCentralDifferences) {
  const Case c = GetParam();
  std::mt19937 rng(42);
  OcpParams prm;
  prm.weights.q_s_scaling = c.scaling;
  prm.perception_objective = c.perception;
  prm.rate_lag_s = c.rate_lag_s;
  const model::CameraMount mount;
  OcpProblem p(prm, mount);
  p.setInitialRate(kInitialRate);
  for (int trial = 0; trial < 4; ++trial) {
    p.setInitialState(randomState(rng, c.s));
    if (c.landmark_frame) p.setLandmarkFrame(landmarkFrameNear(rng, p.initialState(), mount));
    randomTrajectoryReference(rng, mount, &p);
    const Eigen::VectorXd U = randomInputs(rng, p.horizon());
    Eigen::VectorXd g(U.size());
    const double J = p.cost(U.data(), g.data());
    EXPECT_NEAR(J, p.cost(U.data(), nullptr), 1e-12 * std::abs(J));
    const Eigen::VectorXd g_fd = fdCostGradient(p, U);
    const double rel = (g - g_fd).norm() / g_fd.norm();
    EXPECT_LT(rel, kRelTol) << c.name << " trial " << trial << " |g| " << g_fd.norm();
    // Also element-wise for the inputs that matter (the largest entries).
    for (int i = 0; i < U.size(); ++i) {
      EXPECT_NEAR(g[i], g_fd[i], kRelTol * g_fd.norm()) << "input " << i;
    }
  }
}

TEST_P(OcpDerivatives, FovJacobianMatchesCentralDifferences) {
  const Case c = GetParam();
  std::mt19937 rng(7);
  OcpParams prm;
  prm.rate_lag_s = c.rate_lag_s;
  const model::CameraMount mount;
  OcpProblem p(prm, mount);
  p.setInitialRate(kInitialRate);
  const int m = p.numFovConstraints();
  for (int trial = 0; trial < 4; ++trial) {
    p.setInitialState(randomState(rng, c.s));
    const Eigen::VectorXd U = randomInputs(rng, p.horizon(), 0.5);
    Eigen::VectorXd g(m), g2(m);
    RowMajor J(m, U.size());
    p.fovConstraints(U.data(), g.data(), J.data());
    p.fovConstraints(U.data(), g2.data(), nullptr);
    EXPECT_LT((g - g2).cwiseAbs().maxCoeff(), 1e-15);
    const RowMajor J_fd = fdFovJacobian(p, U);
    EXPECT_LT((J - J_fd).norm() / J_fd.norm(), kRelTol) << c.name << " trial " << trial;
    for (int i = 0; i < m; ++i) {
      const double row = J_fd.row(i).norm();
      EXPECT_LT((J.row(i) - J_fd.row(i)).norm(), kRelTol * row + 1e-9)
          << c.name << " row " << i << " (node " << i / kFovPerNode + 1 << ")";
    }
    // The partial Jacobian (rows of nodes 1..5 only, as the screened solver asks) equals those
    // rows of the full one and leaves later rows untouched.
    RowMajor Jp = RowMajor::Constant(m, U.size(), 7.0);
    p.fovConstraints(U.data(), g2.data(), Jp.data(), 5);
    EXPECT_EQ((Jp.topRows(5 * kFovPerNode) - J.topRows(5 * kFovPerNode)).norm(), 0.0);
    EXPECT_TRUE((Jp.bottomRows(m - 5 * kFovPerNode).array() == 7.0).all());
    // Causality: node k's constraints do not depend on u_j for j >= k.
    for (int k = 1; k <= p.horizon(); ++k) {
      EXPECT_EQ(J.block(kFovPerNode * (k - 1), kNu * k, kFovPerNode, U.size() - kNu * k).norm(),
                0.0);
    }
  }
}

TEST_P(OcpDerivatives, GaussNewtonHessianIsTwiceResidualJacobianGram) {
  const Case c = GetParam();
  std::mt19937 rng(3);
  OcpParams prm;
  prm.weights.q_s_scaling = c.scaling;
  prm.perception_objective = c.perception;
  prm.rate_lag_s = c.rate_lag_s;
  const model::CameraMount mount;
  OcpProblem p(prm, mount);
  p.setInitialRate(kInitialRate);
  p.setInitialState(randomState(rng, c.s));
  if (c.landmark_frame) p.setLandmarkFrame(landmarkFrameNear(rng, p.initialState(), mount));
  randomTrajectoryReference(rng, mount, &p);
  Eigen::VectorXd U = randomInputs(rng, p.horizon());
  Eigen::MatrixXd H;
  p.gaussNewtonHessian(U.data(), &H);
  const Eigen::VectorXd r0 = stackedResiduals(p, U, prm);
  Eigen::MatrixXd Jr(r0.size(), U.size());
  for (int i = 0; i < U.size(); ++i) {
    const double h = stepFor(U[i]);
    const double u0 = U[i];
    U[i] = u0 + h;
    const Eigen::VectorXd rp = stackedResiduals(p, U, prm);
    U[i] = u0 - h;
    const Eigen::VectorXd rm = stackedResiduals(p, U, prm);
    U[i] = u0;
    Jr.col(i) = (rp - rm) / (2 * h);
  }
  const Eigen::MatrixXd H_fd = 2.0 * Jr.transpose() * Jr;
  EXPECT_LT((H - H_fd).norm() / H_fd.norm(), kRelTol);
  EXPECT_LT((H - H.transpose()).norm(), 1e-12 * H.norm());
  // Consistency with the cost: ‖r‖² is the objective.
  EXPECT_NEAR(r0.squaredNorm(), p.cost(U.data(), nullptr), 1e-10 * r0.squaredNorm());
}

INSTANTIATE_TEST_SUITE_P(
    RandomStates, OcpDerivatives,
    ::testing::Values(
        Case{"centre", Vec2(0.1, -0.05), "distance", true, Vec3::Zero()},
        Case{"centre_rate_lag", Vec2(0.1, -0.05), "distance", true, Vec3(0.052, 0.052, 0.12)},
        Case{"off_centre", Vec2(-0.5, 0.3), "distance", true, Vec3::Zero()},
        Case{"near_right_edge", Vec2(0.89, 0.0), "distance", true, Vec3(0.03, 0.08, 0.0)},
        Case{"near_corner", Vec2(-0.88, 0.64), "reference_distance", true, Vec3::Zero()},
        Case{"near_bottom_edge", Vec2(0.2, 0.649), "none", false, Vec3(0.052, 0.052, 0.12)},
        Case{"landmark_frame", Vec2(0.1, -0.05), "distance", true, Vec3::Zero(), true},
        Case{"landmark_frame_rate_lag", Vec2(-0.5, 0.3), "distance", true, Vec3(0.052, 0.052, 0.12),
             true}),
    [](const ::testing::TestParamInfo<Case>& info) { return std::string(info.param.name); });

TEST(OcpProblem, LandmarkFrameImageIsTheBearingInTheTagFrame) {
  // Independent oracle: rotation matrices. At node k the bearing in L is
  // n_L = R_lw R_wb R_bc n_c (L static in W), and the image residual is σ √Q_s ([n_L]_z − s*).
  std::mt19937 rng(5);
  OcpParams prm;
  const model::CameraMount mount;
  OcpProblem p(prm, mount);
  for (int trial = 0; trial < 5; ++trial) {
    p.setInitialState(randomState(rng, Vec2(0.2, -0.1)));
    const Quat q_wl = landmarkFrameNear(rng, p.initialState(), mount);
    p.setLandmarkFrame(q_wl);
    p.reference().s_star[p.horizon()] = Vec2(0.05, -0.02);
    p.referenceChanged();
    const Eigen::VectorXd U = testing::randomInputs(rng, p.horizon(), 0.5);
    p.rollout(U.data(), false);
    int checked = 0;
    for (int k = 1; k <= p.horizon(); ++k) {
      const State& x = p.state(k);
      const model::Mat3 R_wb =
          model::fromWxyz(model::Vec4(x.segment<4>(model::kIdxQwb))).toRotationMatrix();
      const Vec3 n_c = model::bearingOf(model::fromWxyz(model::Vec4(x.segment<4>(model::kIdxQcl))));
      const Vec3 n_l =
          q_wl.toRotationMatrix().transpose() * R_wb * mount.q_bc.toRotationMatrix() * n_c;
      if (n_l.z() < 0.1) continue;  // random inputs may turn it away; [·]_z is then floored
      ++checked;
      const double sigma = x[model::kIdxD];  // q_s_scaling: distance
      const double wk = k == p.horizon() ? std::sqrt(prm.weights.terminal_scale) : 1.0;
      OcpProblem::Residual r;
      p.stateResidual(k, x, &r, nullptr);
      for (int i = 0; i < 2; ++i) {
        const double expected = wk * std::sqrt(prm.weights.q_s[i]) * sigma *
                                (n_l[i] / n_l.z() - p.reference().s_star[k][i]);
        EXPECT_NEAR(r[i], expected, 1e-12 * (1.0 + std::abs(expected))) << "node " << k;
      }
    }
    EXPECT_GE(checked, 5);
  }
}

TEST(OcpProblem, LandmarkFrameOfAGateFacingTheReferenceHeadingIsThePapersVirtualCamera) {
  // The paper's landmark faces −x_W with q_wl = q_bc: its frame is the world-aligned virtual
  // camera, so both objectives are the same function of U.
  std::mt19937 rng(9);
  OcpParams prm;
  const model::CameraMount mount;
  OcpProblem paper(prm, mount), landmark(prm, mount);
  const State x0 = randomState(rng, Vec2(-0.3, 0.2));
  paper.setInitialState(x0);
  landmark.setInitialState(x0);
  landmark.setLandmarkFrame(mount.q_bc);
  const Eigen::VectorXd U = testing::randomInputs(rng, paper.horizon());
  const double j = paper.cost(U.data(), nullptr);
  EXPECT_NEAR(landmark.cost(U.data(), nullptr), j, 1e-12 * j);
  landmark.clearLandmarkFrame();
  EXPECT_EQ(landmark.cost(U.data(), nullptr), j);
}

TEST(OcpProblem, CachedRolloutEqualsFreshRollout) {
  std::mt19937 rng(11);
  OcpParams prm;
  prm.rate_lag_s.setZero();  // the rollout is then PcvpcModel::step of the commands themselves
  const model::CameraMount mount;
  OcpProblem a(prm, mount), b(prm, mount);
  const State x0 = randomState(rng, Vec2(0.3, 0.1));
  a.setInitialState(x0);
  b.setInitialState(x0);
  const Eigen::VectorXd U1 = randomInputs(rng, a.horizon());
  const Eigen::VectorXd U2 = randomInputs(rng, a.horizon());
  Eigen::VectorXd g(U1.size());
  a.cost(U1.data(), g.data());                    // fills the cache with U1
  const double j2a = a.cost(U2.data(), nullptr);  // must not reuse U1's rollout
  EXPECT_EQ(j2a, b.cost(U2.data(), nullptr));
  // Rollout states equal PcvpcModel::step applied by hand.
  a.rollout(U2.data(), true);
  const model::PcvpcModel model(mount);
  State x = x0;
  for (int k = 0; k < a.horizon(); ++k) {
    x = model.step(x, U2.segment<kNu>(kNu * k), prm.dt_s);
    EXPECT_LT((x - a.state(k + 1)).norm(), 1e-12);
  }
}

TEST(OcpProblem, RateLagRolloutFollowsTheContinuousLag) {
  // Oracle: the model integrated in 1 ms steps with the body rate of ω̇ = (ω_cmd − ω)/τ solved in
  // closed form at each sub-step's midpoint. The OCP's interval-mean rate must be close to it and
  // much closer than the commands themselves (the rollout without lag).
  std::mt19937 rng(5);
  OcpParams prm;
  prm.rate_lag_s = Vec3(0.052, 0.052, 0.12);
  const model::CameraMount mount;
  OcpProblem lagged(prm, mount);
  prm.rate_lag_s.setZero();
  OcpProblem instant(prm, mount);
  const model::PcvpcModel model(mount);
  const Vec3 tau(0.052, 0.052, 0.12);
  for (int trial = 0; trial < 5; ++trial) {
    const State x0 = randomState(rng, Vec2(0.2, -0.1));
    const Eigen::VectorXd U = randomInputs(rng, lagged.horizon());
    const Vec3 omega0(0.8, -0.5, 0.3);
    lagged.setInitialState(x0);
    lagged.setInitialRate(omega0);
    instant.setInitialState(x0);
    lagged.rollout(U.data(), false);
    instant.rollout(U.data(), false);
    State x = x0;
    Vec3 omega = omega0;
    const int sub = 50;
    const double h = prm.dt_s / sub;
    double err_lag = 0, err_instant = 0;
    for (int k = 0; k < lagged.horizon(); ++k) {
      const Input cmd = U.segment<kNu>(kNu * k);
      for (int i = 0; i < sub; ++i) {
        Input u = cmd;
        for (int a = 0; a < 3; ++a) {
          const double e = std::exp(-0.5 * h / tau[a]);
          u[1 + a] = cmd[1 + a] + (omega[a] - cmd[1 + a]) * e;  // rate at the sub-step midpoint
          omega[a] = cmd[1 + a] + (omega[a] - cmd[1 + a]) * e * e;
        }
        x = model.step(x, u, h);
      }
      const auto attitudeError = [&x](const State& y) {
        return model::unpackState(x).q_wb.angularDistance(model::unpackState(y).q_wb);
      };
      err_lag = std::max(err_lag, attitudeError(lagged.state(k + 1)));
      err_instant = std::max(err_instant, attitudeError(instant.state(k + 1)));
      EXPECT_NEAR(lagged.appliedInput(k)[0], cmd[0], 0.0);  // thrust has no lag
    }
    EXPECT_LT(err_lag, 1.5e-3) << "trial " << trial;  // measured 0.37–0.88 mrad
    EXPECT_GT(err_instant, 50 * err_lag) << "trial " << trial;
  }
}

TEST(OcpProblem, FovConstraintMatchesImageBounds) {
  // g ≤ 0 exactly when the image coordinates are inside [s_min, s_max] (n_z > 0).
  OcpParams prm;
  const model::CameraMount mount;
  OcpProblem p(prm, mount);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> us(-1.5, 1.5);
  for (int i = 0; i < 2000; ++i) {
    const Vec2 s(us(rng), us(rng));
    const State x = model::packState(Vec3::Zero(), model::Quat::Identity(),
                                     model::bearingQuatFromImage(s), 5.0);
    OcpProblem::FovValues g;
    p.fovAt(x, &g, nullptr);
    const bool inside =
        (s.array() <= prm.s_max.array()).all() && (s.array() >= prm.s_min.array()).all();
    EXPECT_EQ(g.maxCoeff() <= 0.0, inside) << s.transpose();
  }
}

}  // namespace
}  // namespace pcvpc::controller
