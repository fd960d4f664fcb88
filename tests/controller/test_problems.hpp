#pragma once
// Random OCP instances for the controller tests: states in front of the landmark, bearings inside
// (or right at the edge of) the FOV, references from the real reference generator.

#include <algorithm>
#include <random>

#include "pcvpc/controller/ocp.hpp"
#include "pcvpc/controller/reference_generator.hpp"
#include "pcvpc/model/bearing.hpp"

namespace pcvpc::controller::testing {

struct RandomProblem {
  State x0;
  Eigen::VectorXd U;
};

/// Independent check of a plan: the inputs rolled through PcvpcModel::step (the body rate through
/// the rate-loop lag from rest, the problem's default initial rate), the worst excess of the image
/// coordinates of nodes first..N over the bounds (image units; 1e9 behind the camera).
inline double planImageExcess(const OcpParams& prm, const model::CameraMount& mount,
                              const State& x0, const Eigen::VectorXd& U, int first = 1) {
  const model::PcvpcModel model(mount);
  const RateLoopLag lag(prm.rate_lag_s, prm.dt_s);
  State x = x0;
  Vec3 omega = Vec3::Zero();
  double worst = -1e9;
  for (int k = 1; k <= prm.horizon; ++k) {
    x = model.step(x, lag.apply(U.segment<kNu>(kNu * (k - 1)), &omega), prm.dt_s);
    if (k < first) continue;
    const Vec3 n = model::bearingOf(model::fromWxyz(model::Vec4(x.segment<4>(model::kIdxQcl))));
    if (n.z() <= 0) return 1e9;
    const Vec2 s = model::homogeneous(n);
    worst = std::max({worst, (s - prm.s_max).maxCoeff(), (prm.s_min - s).maxCoeff()});
  }
  return worst;
}

/// Hover inputs (c = g, ω = 0) over the horizon.
inline Eigen::VectorXd hoverInputs(int horizon) {
  Eigen::VectorXd U(kNu * horizon);
  for (int k = 0; k < horizon; ++k) U.segment<kNu>(kNu * k) << model::kGravity, 0.0, 0.0, 0.0;
  return U;
}

/// The start of the FOV-constrained solver tests: a slow, level vehicle at heading yaw0 ∈
/// [−0.5, 0.5] rad, 3–10 m from the landmark, which it sees near the image edge on `side` (+1:
/// s_x ∈ [0.6, 0.85]). Pair it with pullLandmarkOut(yaw0, side).
struct EdgeStart {
  State x0;
  double yaw0;
};
inline EdgeStart edgeStart(std::mt19937& rng, double side) {
  std::uniform_real_distribution<double> edge(0.6, 0.85), small(-0.3, 0.3), dist(3.0, 10.0),
      yaw(-0.5, 0.5);
  EdgeStart e;
  e.yaw0 = yaw(rng);
  Vec3 v;
  for (int i = 0; i < 3; ++i) v[i] = small(rng);
  const double s_x = side * edge(rng);
  const double s_y = 0.3 * small(rng);
  const double d = dist(rng);
  e.x0 = model::packState(v, model::fromEulerZyx(0.0, 0.0, e.yaw0),
                          model::bearingQuatFromImage(Vec2(s_x, s_y)), d);
  return e;
}

/// A state with bearing at image coordinates s (real camera), random velocity/attitude.
inline State randomState(std::mt19937& rng, const Vec2& s) {
  std::uniform_real_distribution<double> uv(-4.0, 4.0), tilt(-0.4, 0.4), yaw(-1.0, 1.0),
      dist(1.5, 12.0), twist(-M_PI, M_PI);
  const Vec3 v(uv(rng), uv(rng), 0.5 * uv(rng));
  const model::Quat q_wb = model::fromEulerZyx(tilt(rng), tilt(rng), yaw(rng));
  // Bearing quaternion with an arbitrary twist about the bearing (the cost must not care).
  const model::Quat q_cl =
      model::bearingQuatFromImage(s) * model::Quat(Eigen::AngleAxisd(twist(rng), Vec3::UnitZ()));
  return model::packState(v, q_wb, q_cl, dist(rng));
}

/// Inputs near hover with random perturbations inside the bounds.
inline Eigen::VectorXd randomInputs(std::mt19937& rng, int horizon, double spread = 1.0) {
  std::uniform_real_distribution<double> uc(-3.0, 3.0), uw(-1.5, 1.5);
  Eigen::VectorXd U(kNu * horizon);
  for (int k = 0; k < horizon; ++k) {
    U.segment<kNu>(kNu * k) << model::kGravity + spread * uc(rng), spread * uw(rng),
        spread * uw(rng), spread * uw(rng);
  }
  return U;
}

/// Fills the problem's reference from a quarter-circle mission at a random time.
inline void randomTrajectoryReference(std::mt19937& rng, const model::CameraMount& mount,
                                      OcpProblem* p) {
  MissionParams m;
  m.type = "trajectory";
  m.trajectory = "arc";  // the default arc: the paper's quarter circle
  m.speed_mps = 6.0;
  const ReferenceGenerator gen(m, mount);
  std::uniform_real_distribution<double> t(0.0, 3.0);
  gen.generate(t(rng), p->horizon(), p->dt(), &p->reference());
  p->referenceChanged();
}

/// A reference that pulls a landmark seen on `side` (+1: s_x > 0) out of the image: heading turned
/// 1.2 rad towards the other side (pushing it further out), sideways velocity, s* on the other
/// side.
inline void pullLandmarkOut(OcpProblem* p, double yaw0, double side) {
  HorizonReference& ref = p->reference();
  for (int k = 0; k < ref.num_nodes; ++k) {
    ref.q_star[k] = model::fromEulerZyx(0.0, 0.0, yaw0 + side * 1.2);
    ref.v_star[k] = Vec3(0.0, -side * 3.0, 0.0);
    ref.s_star[k] = Vec2(-side * 0.5, 0.0);
  }
  p->referenceChanged();
}

}  // namespace pcvpc::controller::testing
