#pragma once
/// @file
/// The controller node (DESIGN §1, §5 "Real-time scheme"): on each STATE_ESTIMATE (at most
/// max_solve_rate_hz) it solves the OCP from the estimate and queues the whole input sequence; at
/// 20 Hz tick() publishes CONTROL with u[k], k = floor((now − t_start) / dt), so a late solve
/// never leaves the vehicle without a command. With compensate_playback_delay the plan starts at
/// the next tick (t_start), the estimate being propagated there with the command held meanwhile.
/// Publishes MPC_PLAN and REFERENCE after each solve.
///
/// Modes (control_cmd_t): IDLE before the first usable estimate (hover thrust, zero rates);
/// MPC for the first input of a fresh, solved plan; PLAN_HOLD for later inputs of a plan or for a
/// fallen-back (shifted) plan; FAILSAFE when the estimate is older than stale_timeout_s at `now`,
/// the feature is invalid, or the queue ran out (level, hold zero velocity). Never a non-finite
/// command. The node receives no vehicle position, only the estimate.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pcvpc/control_cmd_t.hpp"
#include "pcvpc/controller/controller_params.hpp"
#include "pcvpc/controller/failsafe.hpp"
#include "pcvpc/controller/mpc_controller.hpp"
#include "pcvpc/mpc_plan_t.hpp"
#include "pcvpc/reference_t.hpp"
#include "pcvpc/state_estimate_t.hpp"
#include "pcvpc/transport/node.hpp"

namespace pcvpc::controller {

class ControllerNode : public transport::Node {
 public:
  explicit ControllerNode(const ControllerParams& params,
                          std::unique_ptr<OcpSolver> solver = nullptr);

  std::string name() const override { return "controller"; }
  std::vector<std::string> inputChannels() const override;
  void receive(const std::string& channel, const void* data, int size, std::int64_t now_utime,
               transport::Publisher& out) override;
  std::int64_t tickPeriodUs() const override;
  void tick(std::int64_t now_utime, transport::Publisher& out) override;
  const transport::InputCounters& counters() const override { return counters_; }
  /// Real time: solve from the newest estimate only, never work through a backlog.
  std::vector<std::string> latestOnlyChannels() const override { return inputChannels(); }

  /// Handles an estimate that passed decoding (validates it, may solve and publish).
  void handleEstimate(const state_estimate_t& est, std::int64_t now_utime,
                      transport::Publisher& out);
  /// Publishes commandAt(now_utime) and remembers it as the command the vehicle holds.
  void publishCommand(std::int64_t now_utime, transport::Publisher& out);
  /// The command tick() publishes at now_utime.
  control_cmd_t commandAt(std::int64_t now_utime) const;

  const MpcController& mpc() const { return mpc_; }
  MpcController& mpc() { return mpc_; }
  std::int64_t solves() const { return solves_; }
  bool missionStarted() const { return mission_started_; }
  /// Mission time [s] of an estimate time (0 before the mission clock starts).
  double missionTime(std::int64_t utime) const;
  const ControllerParams& params() const { return params_; }

  /// Message conversions (one place, round-trip tested).
  static void toPlanMessage(const Plan& plan, std::int64_t now_utime, std::int64_t failures,
                            mpc_plan_t* msg);
  /// `check` fills the profile flag and the thrust excess.
  static void toReferenceMessage(const HorizonReference& ref, std::int64_t utime, double dt_s,
                                 double mission_time_s,
                                 const ReferenceGenerator::ProfileCheck& check, reference_t* msg);
  /// x = [v_w, q_wb, q_cl, d] of an estimate (quaternions normalised).
  static State stateOf(const state_estimate_t& est);

 private:
  ControllerParams params_;
  MpcController mpc_;
  FailsafeLaw failsafe_;
  transport::InputCounters counters_;
  transport::MonotonicGate gate_;

  bool has_estimate_ = false;  // a usable (initialised) estimate was received
  state_estimate_t last_;      // the latest usable estimate
  bool mission_started_ = false;
  std::int64_t mission_t0_utime_ = 0;
  bool has_ticked_ = false;
  std::int64_t last_tick_utime_ = 0;
  model::Input last_command_;  // published at the last tick, held by the vehicle since
  bool has_solved_ = false;
  std::int64_t last_solved_image_utime_ = 0;  // image of the estimate the last solve used
  std::int64_t last_solve_utime_ = 0;
  std::int64_t predicted_solve_us_ = 0;  // the previous solve's duration, capped
  std::int64_t solves_ = 0;
  mpc_plan_t plan_msg_;
  reference_t ref_msg_;
};

}  // namespace pcvpc::controller
