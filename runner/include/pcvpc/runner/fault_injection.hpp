#pragma once
/// @file
/// Faults the lockstep runner injects that the scenario's sensor faults cannot express: malformed
/// messages on the flight channels (a misbehaving or hostile process on the bus) and a burst of
/// solver failures in the controller (the OCP solver giving up on consecutive problems). The
/// sensor faults (frame drops, occlusions, dropouts) are the scenario's (sim/scenario.hpp); node
/// restarts are LockstepRunner::scheduleRestart.

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "pcvpc/controller/controller_params.hpp"
#include "pcvpc/controller/ocp_solver.hpp"

namespace pcvpc::runner {

/// Makes malformed payloads for the flight channels (IMU, VELOCITY, HEADING, CAMERA, TAG,
/// STATE_ESTIMATE, CONTROL, MPC_PLAN, REFERENCE, SIM_STATUS, NODE_HEALTH). Each starts as a valid,
/// plausible encoding of the channel's type stamped with the publication time, then is broken one
/// of three ways, chosen at random:
///  - length-lying: an int32 that could be a length field (1 … the bytes after it) rewritten to
///    −1, 0, one too many or INT32_MAX (what makes lcm-gen's decoder throw or allocate);
///  - truncated: cut anywhere after the fingerprint;
///  - bit-flipped: 1–8 random bits after the fingerprint flipped.
/// A mutant that transport::decodeChecked() still accepts is a plausible forgery, which input
/// validation cannot and does not claim to stop: it is broken again (after a few tries, cut to
/// the fingerprint). So every payload is one a correct receiver drops. At most 2 kB each. The
/// valid encodings carry `flight_id` (a misbehaving process of the flight itself; a mutant that
/// changes only the id is one the runners drop as another flight's).
class MalformedMessages {
 public:
  explicit MalformedMessages(std::uint64_t seed, std::int64_t flight_id = 0);
  ~MalformedMessages();
  MalformedMessages(MalformedMessages&&) noexcept;
  MalformedMessages& operator=(MalformedMessages&&) noexcept;

  /// The channels, in the order next() cycles through them.
  static const std::vector<std::string>& channels();
  /// The next message: the next channel of channels() and a malformed payload for it, stamped
  /// `utime` [us] (the receivers' clock: a payload is never rejected for its time alone).
  std::pair<std::string, std::vector<std::uint8_t>> next(std::int64_t utime);
  /// A malformed payload for `channel` (one of channels()) stamped `utime` [us].
  std::vector<std::uint8_t> make(const std::string& channel, std::int64_t utime);
  /// The valid, plausible encoding for `channel` that make() starts from, stamped `utime` [us]
  /// (any value: badly stamped but well-formed messages).
  std::vector<std::uint8_t> wellFormed(const std::string& channel, std::int64_t utime) const;

  /// How the payloads made so far were broken.
  struct Tally {
    long lying = 0, truncated = 0, flipped = 0, cut_to_fingerprint = 0;
    long total() const { return lying + truncated + flipped + cut_to_fingerprint; }
  };
  const Tally& tally() const { return tally_; }

  struct Channel;  ///< a channel's valid encoding and its receive check (fault_injection.cpp)

 private:
  std::vector<Channel> channels_;
  std::mt19937_64 rng_;
  std::size_t next_ = 0;
  Tally tally_;
  std::int64_t flight_id_;
};

/// An OCP solver that fails `count` consecutive solves from the first solve at or after
/// `from_utime` on (a failed SolveResult, U untouched: the controller falls back to its shifted
/// plan as after a real failure), and otherwise delegates to the solver params.solver selects
/// (built at the first solve, for the problem's dimensions). The time comes from `clock_utime`,
/// which the trial advances with the runner.
class FailureBurstSolver : public controller::OcpSolver {
 public:
  FailureBurstSolver(const controller::ControllerParams& params,
                     std::shared_ptr<const std::int64_t> clock_utime, std::int64_t from_utime,
                     int count);
  std::string name() const override;
  controller::SolveResult solve(controller::OcpProblem& problem, Eigen::VectorXd& U,
                                bool warm_started) override;
  int injected() const { return injected_; }  ///< failures returned so far

 private:
  controller::SolverParams params_;
  std::unique_ptr<controller::OcpSolver> inner_;
  std::shared_ptr<const std::int64_t> clock_utime_;
  std::int64_t from_utime_;
  int count_;
  int injected_ = 0;
};

}  // namespace pcvpc::runner
