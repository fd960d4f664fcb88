#include "pcvpc/controller/mpc_controller.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "pcvpc/controller/penalty_solver.hpp"
#include "pcvpc/params/params.hpp"

namespace pcvpc::controller {

MpcController::MpcController(const ControllerParams& params, std::unique_ptr<OcpSolver> solver)
    // Experiments build params in code; switches of the formulation left unset are the mission's.
    : params_(pcvpc::params::validated(
          withLensFovBound(withMissionFormulation(params), &fov_warning_))),
      problem_(params_.ocp, params_.camera_mount),
      refgen_(params_.mission, params_.camera_mount),
      solver_(solver ? std::move(solver) : makeSolver(params_.solver, problem_)) {
  refgen_.setFieldOfView(params_.ocp.s_min, params_.ocp.s_max, params_.ocp.n_z_min);
  u_warm_.setZero(problem_.numVariables());
  u_.setZero(problem_.numVariables());
  refgen_.setHeadingVirtualCamera(params_.ocp.heading_virtual_camera);
  if (params_.solver.penalty_fallback) {
    penalty_solver_ = std::make_unique<PenaltyOcpSolver>(params_.solver, problem_.numVariables(),
                                                         problem_.horizon());
  }
}

void MpcController::shiftInputs(const Plan& previous, std::int64_t utime, Eigen::VectorXd* U) {
  const int n_prev = previous.horizon;
  const int n = static_cast<int>(U->size()) / kNu;
  const double shift =
      std::max(0.0, 1e-6 * static_cast<double>(utime - previous.start_utime) / previous.dt_s);
  for (int k = 0; k < n; ++k) {
    const double j = k + shift;
    const int i0 = static_cast<int>(std::floor(j));
    const double a = j - i0;
    const int lo = std::min(i0, n_prev - 1);
    const int hi = std::min(i0 + 1, n_prev - 1);
    U->segment<kNu>(kNu * k) = (1.0 - a) * previous.u[lo] + a * previous.u[hi];
  }
}

void MpcController::hoverWarmStart(const Vec3& omega_b, Eigen::VectorXd* U) const {
  const int n = problem_.horizon();
  for (int k = 0; k < n; ++k) U->segment<kNu>(kNu * k) << model::kGravity, 0.0, 0.0, 0.0;
  if (omega_b.allFinite()) {
    U->segment<3>(1) =
        omega_b.cwiseMax(-params_.ocp.omega_max_rad_s).cwiseMin(params_.ocp.omega_max_rad_s);
  }
}

void MpcController::updateLandmarkFrame(const Quat& q_wl) {
  if (!params_.ocp.landmark_orientation_objective ||
      (params_.mission.type != "gate_reach" && !refgen_.isGateSequence())) {
    return;
  }
  if (!q_wl.coeffs().allFinite() || std::abs(q_wl.norm() - 1.0) > 0.1) return;  // hold the last
  q_wl_ = q_wl.normalized();
  has_q_wl_ = true;
  problem_.setLandmarkFrame(q_wl_);
  refgen_.setLandmarkFrame(q_wl_);
}

void MpcController::useHeadingCamera(double mission_time_s) {
  if (!refgen_.headingVirtualCamera()) return;
  problem_.setLandmarkFrame(refgen_.virtualCameraFrame(mission_time_s));
}

void MpcController::fillPlan(const Eigen::VectorXd& U) {
  const int n = problem_.horizon();
  plan_.horizon = n;
  plan_.dt_s = problem_.dt();
  problem_.rollout(U.data(), false);
  for (int k = 0; k <= n; ++k) {
    plan_.x[k] = problem_.state(k);
    plan_.s_pred[k] = OcpProblem::imageOf(plan_.x[k]);
  }
  for (int k = 0; k < n; ++k) plan_.u[k] = U.segment<kNu>(kNu * k);
  plan_.cost = problem_.costTerms(U.data());
  plan_.max_violation = problem_.maxFovViolation(U.data());
  plan_.min_image_margin = problem_.minImageMargin(U.data());
}

State MpcController::predict(const State& x, const Input& u, double duration_s,
                             Vec3* omega_b) const {
  if (!(duration_s > 0.0)) return x;
  const int steps = static_cast<int>(std::ceil(duration_s / 0.01));
  const double h = duration_s / steps;
  const RateLoopLag lag(params_.ocp.rate_lag_s, h);
  const bool lagged = omega_b->allFinite();
  State xp = x;
  for (int i = 0; i < steps; ++i) {
    xp = problem_.model().step(xp, lagged ? lag.apply(u, omega_b) : u, h);
  }
  return xp;
}

State MpcController::predictAlongPlan(const Plan& plan, std::int64_t utime, Vec3* omega_b) const {
  State x = plan.x[0];
  Vec3 omega = plan.omega0;
  const double t = 1e-6 * static_cast<double>(utime - plan.start_utime);
  const int n = plan.horizon;
  const RateLoopLag& lag = problem_.rateLag();  // the plan's intervals are the problem's
  for (int k = 0; k < n && t > k * plan.dt_s; ++k) {
    const double len = std::min(plan.dt_s, t - k * plan.dt_s);
    if (len >= plan.dt_s) {
      // A whole interval: the plan's own node (the same RK4 step as its rollout).
      if (lag.active) omega = lag.next(omega, plan.u[k].segment<3>(model::kIdxOmega));
      x = plan.x[k + 1];
    } else {
      x = predict(x, plan.u[k], len, &omega);
    }
  }
  if (t > n * plan.dt_s) x = predict(x, plan.u[n - 1], t - n * plan.dt_s, &omega);
  *omega_b = omega;
  return x;
}

bool MpcController::prepare(std::int64_t start_utime, const model::TimeScale& mission_clock) {
  const double mission_time_s = mission_clock.s0;
  const auto t_start = std::chrono::steady_clock::now();
  prepared_ = false;
  if (!solver_->supportsPreparation() || !has_previous_ || always_cold_ || !previous_.valid) {
    return false;
  }
  useHeadingCamera(mission_time_s);
  if (!refgen_.generate(mission_clock, problem_.horizon(), problem_.dt(), &problem_.reference())) {
    return false;
  }
  Vec3 omega0 = previous_.omega0;
  const State x0 = predictAlongPlan(previous_, start_utime, &omega0);
  if (!x0.allFinite()) return false;
  problem_.referenceChanged();
  problem_.setInitialState(x0);
  problem_.setInitialRate(omega0);
  shiftInputs(previous_, start_utime, &u_warm_);
  for (int k = 0; k < problem_.horizon(); ++k) {
    auto u = u_warm_.segment<kNu>(kNu * k);
    u = u.cwiseMax(problem_.inputLower()).cwiseMin(problem_.inputUpper());
  }
  prepared_ = solver_->prepare(problem_, u_warm_);
  prepared_start_utime_ = start_utime;
  prepared_mission_time_s_ = mission_time_s;
  prepared_mission_rate_ = mission_clock.rate0;
  prepared_generation_ = generation_;
  last_prepare_ms_ =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count();
  prepared_ms_ = last_prepare_ms_;
  if (prepared_) {
    ++preparations_;
    max_prepare_ms_ = std::max(max_prepare_ms_, last_prepare_ms_);
  }
  return prepared_;
}

const Plan& MpcController::solve(const State& x0, const Vec3& omega_b, std::int64_t estimate_utime,
                                 double mission_time_s) {
  SolveRequest r;
  r.x_estimate = x0;
  r.omega_b = omega_b;
  r.estimate_utime = estimate_utime;
  r.start_utime = estimate_utime;
  r.mission_time_s = mission_time_s;
  return solve(r);
}

const Plan& MpcController::solve(const SolveRequest& req) {
  const auto t_start = std::chrono::steady_clock::now();
  const std::int64_t start_utime = std::max(req.start_utime, req.estimate_utime);
  const double mission_time_s = req.mission_time_s;
  const model::TimeScale mission_clock{mission_time_s, req.mission_rate, req.mission_rate_dot};
  const Vec3& omega_b = req.omega_b;
  State x0 = req.x_estimate;
  Vec3 omega0 = omega_b;  // the body rate at x0, where the OCP's rate-loop lag starts
  if (x0.allFinite()) {
    x0.segment<4>(model::kIdxQwb).normalize();
    x0.segment<4>(model::kIdxQcl).normalize();
    if (req.u_held.allFinite()) {
      x0 = predict(x0, req.u_held, 1e-6 * static_cast<double>(start_utime - req.estimate_utime),
                   &omega0);
    }
  }
  const bool warm = has_previous_ && !always_cold_;
  if (refgen_.isGateSequence() && req.target_index >= 0 && req.target_index != refgen_.target()) {
    // Handover: the feature is now the next gate's tag; the reference is re-expressed relative
    // to it and the landmark frame of the previous tag is forgotten. A preparation made ahead
    // was for the previous tag.
    refgen_.setTarget(req.target_index);
    problem_.clearLandmarkFrame();
    has_q_wl_ = false;
    if (prepared_) ++discarded_preparations_;
    prepared_ = false;
  }
  updateLandmarkFrame(req.q_wl);
  // A preparation made ahead serves this request when it was made for the same previous plan,
  // (nearly) the same plan start and the matching mission clock.
  const bool use_prepared =
      prepared_ && warm && solver_->prepared() && prepared_generation_ == generation_ &&
      x0.allFinite() && std::abs(start_utime - prepared_start_utime_) <= kPreparedStartTolUs &&
      std::abs(req.mission_rate - prepared_mission_rate_) <= 1e-3 &&
      std::abs((mission_time_s - prepared_mission_time_s_) -
               prepared_mission_rate_ * 1e-6 *
                   static_cast<double>(start_utime - prepared_start_utime_)) <= 1e-3;
  if (prepared_ && !use_prepared) ++discarded_preparations_;
  prepared_ = false;
  if (!use_prepared) useHeadingCamera(mission_time_s);
  if (!use_prepared &&
      !refgen_.generate(mission_clock, problem_.horizon(), problem_.dt(), &problem_.reference())) {
    // A NaN reference would make the solver's iterate NaN, a point behind the camera a plan
    // towards nonsense: keep the previous plan on record and let the caller stop flying it.
    plan_.reference_valid = false;
    plan_.fallback = true;
    plan_.status = SolveStatus::kFailedShifted;
    plan_.evaluations = 0;
    plan_.message = "reference unusable (non-finite or behind the camera)";
    plan_.solve_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start)
            .count();
    return plan_;
  }
  if (!use_prepared) {
    problem_.referenceChanged();
    if (warm) {
      shiftInputs(previous_, start_utime, &u_warm_);
    } else {
      hoverWarmStart(omega_b, &u_warm_);
    }
    // The warm start must itself respect the input bounds (it is also the fallback).
    for (int k = 0; k < problem_.horizon(); ++k) {
      auto u = u_warm_.segment<kNu>(kNu * k);
      u = u.cwiseMax(problem_.inputLower()).cwiseMin(problem_.inputUpper());
    }
  }  // else problem_'s reference and u_warm_ are the prepared ones
  problem_.setInitialState(x0);
  problem_.setInitialRate(omega0);
  u_ = u_warm_;

  double inline_prepare_ms = 0.0;
  SolveResult res;
  if (use_prepared) {
    res = solver_->feedback(problem_, u_);
  } else if (warm && solver_->supportsPreparation()) {
    // No preparation ahead for this request: prepare here (timed), then the feedback.
    const auto t_prep = std::chrono::steady_clock::now();
    if (solver_->prepare(problem_, u_)) {
      inline_prepare_ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_prep)
              .count();
      res = solver_->feedback(problem_, u_);
    } else {
      res.status = SolveStatus::kFailedShifted;
      res.message = "preparation failed (non-finite derivatives or Hessian)";
    }
  } else {
    res = solver_->solve(problem_, u_, warm);
  }
  SolveStatus status = res.status;
  bool use_iterate = res.usable() && u_.allFinite();
  if (!use_iterate) status = SolveStatus::kFailedShifted;
  if (use_iterate) {
    const double viol = problem_.maxFovViolation(u_.data());
    if (!(viol <= params_.solver.fov_tolerance)) {
      status = SolveStatus::kInfeasible;
      // Publish the shifted previous plan unless it violates the constraint even more (e.g. the
      // estimate itself is at the image edge and no input can fix node 1).
      const double viol_shifted = problem_.maxFovViolation(u_warm_.data());
      use_iterate = std::isfinite(viol) && !(viol_shifted < viol);
    }
  }
  if (status == SolveStatus::kFailedShifted || status == SolveStatus::kInfeasible) {
    ++failures_;
    // The hard-FOV problem has no (found) solution from this state: solve it with the FOV
    // constraint as an exact penalty before ever publishing the shifted previous plan, which was
    // solved from an older state.
    if (penalty_solver_) {
      u_penalty_ = u_warm_;
      const SolveResult pen = penalty_solver_->solve(problem_, u_penalty_, warm);
      if (pen.usable() && u_penalty_.allFinite()) {
        u_ = u_penalty_;
        use_iterate = true;
        status = SolveStatus::kPenalty;
        ++penalty_plans_;
      }
    }
  }
  if (!use_iterate) {
    u_ = u_warm_;
    ++shifted_plans_;
  }
  fillPlan(u_);
  plan_.valid = true;
  plan_.estimate_utime = req.estimate_utime;
  plan_.start_utime = start_utime;
  plan_.evaluations = res.evaluations;
  plan_.status = status;
  plan_.nlopt_code = res.nlopt_code;
  plan_.fallback = !use_iterate;
  plan_.reference_valid = true;
  plan_.cold_start = !warm;
  plan_.message = res.message;
  plan_.prepared_ahead = use_prepared;
  plan_.prepare_ms = use_prepared ? prepared_ms_ : inline_prepare_ms;
  plan_.omega0 = problem_.initialRate();
  plan_.mission_time_s = mission_time_s;
  plan_.solve_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count();
  previous_ = plan_;
  has_previous_ = true;
  ++generation_;
  return plan_;
}

}  // namespace pcvpc::controller
