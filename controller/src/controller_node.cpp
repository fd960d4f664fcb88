#include "pcvpc/controller/controller_node.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <mutex>
#include <set>
#include <string>

#include "pcvpc/controller/estimate_acceptance.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"

namespace pcvpc::controller {
namespace {

// Prints `line` to stderr the first time this process sees it (experiments build many
// controllers for the same mission; one line says it).
void warnOnce(const std::string& line) {
  static std::mutex mutex;
  static std::set<std::string> seen;
  const std::lock_guard<std::mutex> lock(mutex);
  if (seen.insert(line).second) std::cerr << line << std::endl;
}

/// The plan message's status constant for a solve's outcome.
std::int32_t planStatusOf(SolveStatus s) {
  switch (s) {
    case SolveStatus::kOk:
      return mpc_plan_t::STATUS_OK;
    case SolveStatus::kMaxEval:
      return mpc_plan_t::STATUS_MAXEVAL;
    case SolveStatus::kRoundoff:
      return mpc_plan_t::STATUS_ROUNDOFF;
    case SolveStatus::kFailedShifted:
      return mpc_plan_t::STATUS_FAILED_SHIFTED;
    case SolveStatus::kInfeasible:
      return mpc_plan_t::STATUS_INFEASIBLE;
  }
  return mpc_plan_t::STATUS_FAILED_SHIFTED;  // unreachable: every enumerator is handled above
}

}  // namespace

ControllerNode::ControllerNode(const ControllerParams& params, std::unique_ptr<OcpSolver> solver)
    : params_(params), mpc_(params, std::move(solver)), failsafe_(params.failsafe, params.ocp) {
  last_command_ = failsafe_.hover();
  const std::string warning = mpc_.referenceGenerator().profileWarning();
  if (!warning.empty()) warnOnce("controller: " + warning);
}

std::vector<std::string> ControllerNode::inputChannels() const {
  return {transport::kStateEstimate};
}

std::int64_t ControllerNode::tickPeriodUs() const {
  return static_cast<std::int64_t>(std::llround(1e6 / params_.playback_rate_hz));
}

double ControllerNode::missionTime(std::int64_t utime) const {
  if (!mission_started_) return 0.0;
  return std::max(0.0, 1e-6 * static_cast<double>(utime - mission_t0_utime_));
}

State ControllerNode::stateOf(const state_estimate_t& est) {
  State x;
  x.segment<3>(model::kIdxV) = Eigen::Map<const Vec3>(est.v_w);
  x.segment<4>(model::kIdxQwb) = Eigen::Map<const Vec4>(est.q_wb).normalized();
  x.segment<4>(model::kIdxQcl) = Eigen::Map<const Vec4>(est.q_cl).normalized();
  x[model::kIdxD] = est.distance;
  return x;
}

void ControllerNode::receive(const std::string& channel, const void* data, int size,
                             std::int64_t now_utime, transport::Publisher& out) {
  if (channel != transport::kStateEstimate) return;
  const auto est = transport::decodeChecked<state_estimate_t>(data, size, now_utime, &counters_);
  if (!est) return;
  handleEstimate(*est, now_utime, out);
}

void ControllerNode::handleEstimate(const state_estimate_t& est, std::int64_t now_utime,
                                    transport::Publisher& out) {
  // handleEstimate may be called without decodeChecked: acceptEstimate checks finiteness too.
  if (!acceptEstimate(est, has_estimate_ ? &last_ : nullptr, &counters_)) return;
  last_ = est;
  has_estimate_ = true;
  if (!est.feature_valid) return;
  if (!mission_started_) {
    mission_started_ = true;
    mission_t0_utime_ = est.utime;
  }
  const double min_period_us = 1e6 / params_.max_solve_rate_hz;
  const bool new_image = est.image_utime > last_solved_image_utime_;
  if (has_solved_ && !(params_.solve_on_new_image && new_image) &&
      static_cast<double>(est.utime - last_solve_utime_) < min_period_us - 500.0) {
    return;
  }
  last_solved_image_utime_ = est.image_utime;
  has_solved_ = true;
  last_solve_utime_ = est.utime;
  ++solves_;
  SolveRequest req;
  req.x_estimate = stateOf(est);
  req.omega_b = Eigen::Map<const Vec3>(est.omega_b);
  req.estimate_utime = est.utime;
  req.start_utime = est.utime;
  if (params_.publish_on_solve) {
    // The plan starts when it is published — now, or where the previous solve's duration says
    // this solve will end — and its first input goes out as soon as it is solved.
    req.start_utime =
        std::max(now_utime, est.utime) + (params_.predict_solve_time ? predicted_solve_us_ : 0);
    req.u_held = has_ticked_ ? last_command_ : failsafe_.hover();
  } else if (params_.compensate_playback_delay) {
    const std::int64_t next_tick = has_ticked_ ? last_tick_utime_ + tickPeriodUs() : now_utime;
    req.start_utime = std::max({next_tick, now_utime, est.utime});
    req.u_held = has_ticked_ ? last_command_ : failsafe_.hover();
  }
  req.mission_time_s = missionTime(req.start_utime);
  const Plan& plan = mpc_.solve(req);
  predicted_solve_us_ = static_cast<std::int64_t>(
      std::llround(1e3 * std::clamp(plan.solve_ms, 0.0, 1e3 * params_.max_predicted_solve_s)));
  toPlanMessage(plan, now_utime, mpc_.failures(), &plan_msg_);
  if (transport::allFinite(plan_msg_)) out.publish(transport::kMpcPlan, plan_msg_);
  toReferenceMessage(mpc_.reference(), plan.start_utime, plan.dt_s, req.mission_time_s,
                     mpc_.referenceGenerator().profileCheck(), &ref_msg_);
  if (transport::allFinite(ref_msg_)) out.publish(transport::kReference, ref_msg_);
  if (params_.publish_on_solve) publishCommand(now_utime, out);
}

control_cmd_t ControllerNode::commandAt(std::int64_t now_utime) const {
  control_cmd_t cmd{};
  cmd.utime = now_utime;
  model::Input u = failsafe_.hover();
  std::int8_t mode = control_cmd_t::MODE_IDLE;
  cmd.estimate_utime = 0;
  if (has_estimate_) {
    cmd.estimate_utime = last_.utime;
    const double age_s = 1e-6 * static_cast<double>(now_utime - last_.utime);
    const Plan& plan = mpc_.plan();
    mode = control_cmd_t::MODE_FAILSAFE;
    const Vec3 v_w = Eigen::Map<const Vec3>(last_.v_w);
    const model::Quat q_wb = model::fromWxyz(last_.q_wb);
    if (age_s > params_.stale_timeout_s) {
      u = failsafe_.forAge(age_s, v_w, q_wb);
    } else if (!last_.feature_valid || !plan.valid) {
      u = failsafe_.command(v_w, q_wb);
    } else {
      // Interval of the plan at now; a quarter tick of slack absorbs tick jitter around the
      // interval boundaries the plan was aligned to.
      const double dt_us = plan.dt_s * 1e6;
      const double since =
          static_cast<double>(now_utime - plan.start_utime) + 0.25 * tickPeriodUs();
      const auto k = static_cast<long>(std::floor(std::max(0.0, since) / dt_us));
      if (k < plan.horizon) {
        u = plan.u[static_cast<std::size_t>(k)];
        mode = (k == 0 && !plan.fallback) ? control_cmd_t::MODE_MPC : control_cmd_t::MODE_PLAN_HOLD;
        cmd.estimate_utime = plan.estimate_utime;
      } else {
        u = failsafe_.command(v_w, q_wb);  // the queue ran out
      }
    }
  }
  failsafe_.fill(u, mode, &cmd);
  return cmd;
}

void ControllerNode::tick(std::int64_t now_utime, transport::Publisher& out) {
  publishCommand(now_utime, out);
}

void ControllerNode::publishCommand(std::int64_t now_utime, transport::Publisher& out) {
  const control_cmd_t cmd = commandAt(now_utime);
  out.publish(transport::kControl, cmd);
  last_command_ << cmd.thrust, cmd.omega_b[0], cmd.omega_b[1], cmd.omega_b[2];
  last_tick_utime_ = now_utime;
  has_ticked_ = true;
}

void ControllerNode::toPlanMessage(const Plan& plan, std::int64_t now_utime, std::int64_t failures,
                                   mpc_plan_t* msg) {
  const int n = plan.horizon;
  msg->utime = now_utime;
  msg->estimate_utime = plan.estimate_utime;
  msg->start_utime = plan.start_utime;
  msg->horizon = n;
  msg->dt = plan.dt_s;
  msg->num_nodes = n + 1;
  msg->x.resize(static_cast<std::size_t>(n + 1));
  msg->s_pred.resize(static_cast<std::size_t>(n + 1));
  msg->u.resize(static_cast<std::size_t>(n));
  for (int k = 0; k <= n; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    msg->x[ks].assign(plan.x[ks].data(), plan.x[ks].data() + model::kNx);
    msg->s_pred[ks].assign(plan.s_pred[ks].data(), plan.s_pred[ks].data() + 2);
    if (k < n) msg->u[ks].assign(plan.u[ks].data(), plan.u[ks].data() + model::kNu);
  }
  msg->cost_visual = plan.cost.visual;
  msg->cost_perception = plan.cost.perception;
  msg->cost_action = plan.cost.action;
  msg->cost_input = plan.cost.input;
  msg->cost_total = plan.cost.total();
  msg->solve_ms = plan.solve_ms;
  msg->iterations = plan.evaluations;
  msg->status = planStatusOf(plan.status);
  msg->failures = static_cast<std::int32_t>(failures);
  msg->min_image_margin = plan.min_image_margin;
}

void ControllerNode::toReferenceMessage(const HorizonReference& ref, std::int64_t utime,
                                        double dt_s, double mission_time_s,
                                        const ReferenceGenerator::ProfileCheck& check,
                                        reference_t* msg) {
  const int nodes = ref.num_nodes;
  msg->utime = utime;
  msg->flags = check.infeasible ? reference_t::FLAG_INFEASIBLE_PROFILE : 0;
  msg->thrust_excess_m_s2 = check.thrust_excess_m_s2;
  msg->num_nodes = nodes;
  msg->dt = dt_s;
  msg->mission_time_s = mission_time_s;
  msg->s_star.resize(static_cast<std::size_t>(nodes));
  msg->d_star.resize(static_cast<std::size_t>(nodes));
  msg->v_star.resize(static_cast<std::size_t>(nodes));
  msg->q_star.resize(static_cast<std::size_t>(nodes));
  for (int k = 0; k < nodes; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    msg->s_star[ks] = {ref.s_star[ks].x(), ref.s_star[ks].y()};
    msg->d_star[ks] = ref.d_star[ks];
    msg->v_star[ks] = {ref.v_star[ks].x(), ref.v_star[ks].y(), ref.v_star[ks].z()};
    const model::Quat& q = ref.q_star[ks];
    msg->q_star[ks] = {q.w(), q.x(), q.y(), q.z()};
  }
}

}  // namespace pcvpc::controller
