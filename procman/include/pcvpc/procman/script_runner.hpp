#pragma once
/// @file
/// Executes one script of a Config against a ProcessManager, one action at a time.
///
/// Wait semantics (procman waits forever; here impossible waits fail instead of hanging):
/// - `... wait "running"` / `wait ... status "running"`: satisfied once every command of the target
///   is running or has been spawned since the action began (a quick command that already ran and
///   exited counts). It fails if a command failed to start, or exited and is not going to be
///   respawned, before that.
/// - `... wait "stopped"` / `wait ... status "stopped"`: satisfied once every command of the target
///   is stopped, exited or failed, with nothing left in its process group. It never fails by
///   itself; the launcher's `--timeout` bounds it.
/// - `run_script` runs the other script to completion, then continues.

#include <string>
#include <vector>

#include "pcvpc/procman/process_manager.hpp"

namespace pcvpc::procman {

class ScriptRunner {
 public:
  enum class Result { kRunning, kDone, kFailed };

  /// @throws std::invalid_argument if the manager's config has no such script.
  ScriptRunner(ProcessManager& manager, const std::string& script_name);

  /// Advances as far as possible without blocking. Call after ProcessManager::poll().
  Result step();
  Result result() const { return result_; }
  /// Why the script failed ("" otherwise).
  const std::string& error() const { return error_; }
  /// `script "name": <action>` for the action being executed or waited on ("" when finished).
  std::string current() const;

 private:
  struct Frame {
    const Script* script;
    std::size_t next;
  };
  enum class Waiting { kNone, kTime, kRunning, kStopped };

  void begin(const ScriptAction& a);
  Result checkWait();
  Result fail(const std::string& why);

  ProcessManager& manager_;
  std::vector<Frame> stack_;
  const ScriptAction* action_ = nullptr;
  const Script* action_script_ = nullptr;
  Waiting waiting_ = Waiting::kNone;
  Clock::time_point wait_until_{};
  std::vector<std::size_t> targets_;
  std::vector<int> generations_;  // of targets_ when the action began
  Result result_ = Result::kRunning;
  std::string error_;
};

}  // namespace pcvpc::procman
