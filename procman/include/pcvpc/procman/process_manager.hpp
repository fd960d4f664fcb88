#pragma once
/// @file
/// Starts, stops, respawns and monitors the commands of a procman Config on the local host.
///
/// Each command runs as the leader of its own process group (setpgid), so stopping signals the
/// whole tree: `stop_signal` to the group, then SIGKILL to the group once `stop_time_allowed` has
/// passed. A command counts as stopped only when its leader has been reaped *and* no live process
/// remains in its group; a leader that exits on its own has its leftover group members stopped the
/// same way (so nothing it forked outlives it). Children get PR_SET_PDEATHSIG(SIGKILL) as a
/// backstop in case the launcher itself dies, and the manager becomes a child subreaper so that
/// orphaned grandchildren are reaped here instead of lingering as zombies. With
/// `orphan_watchdog`, a forked watchdog also kills the remaining groups if the launcher is
/// SIGKILLed.
///
/// Commands with `auto_respawn` that exit while ordered to run are started again after a back-off
/// that starts at `respawn_initial_s`, doubles up to `respawn_max_s`, and resets once a run has
/// lasted `respawn_reset_after_s`. stdout and stderr of each command go to
/// `<log_dir>/<command>.log` (appended across restarts, with a header line per start and exit).
///
/// Single-threaded and poll-driven: call poll() often (every 10–50 ms) from one thread.

#include <sys/types.h>

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "pcvpc/procman/config.hpp"
#include "pcvpc/procman/exec_line.hpp"

namespace pcvpc::procman {

using Clock = std::chrono::steady_clock;

enum class ProcState {
  kStopped,      ///< never started, or stopped on order
  kRunning,      ///< leader alive
  kStopping,     ///< stop signal sent (or leader gone, group draining); SIGKILL at the deadline
  kExited,       ///< exited on its own and will not be respawned
  kRespawnWait,  ///< exited on its own; auto_respawn will start it after the back-off
  kFailed,       ///< could not be started (undefined variable, program not found, exec error)
};
const char* stateName(ProcState s);

struct ManagerOptions {
  std::string log_dir = "procman_logs";  ///< created if missing
  double respawn_initial_s = 0.1;  ///< [s] first back-off: a crashed flight node is back at once
  double respawn_max_s = 10.0;     ///< [s] back-off cap
  double respawn_reset_after_s = 30.0;  ///< [s] a run this long resets the back-off
  bool become_subreaper = true;         ///< prctl(PR_SET_CHILD_SUBREAPER) on this process
  /// Also reap children that belong to no managed group (strays reparented to a subreaper).
  /// Only for a process whose children are all managed here (the launcher binary).
  bool reap_any_child = false;
  /// Fork a small watchdog process that SIGKILLs every live command process group if this
  /// process dies without cleaning up (e.g. SIGKILL), reaching the grandchildren that
  /// PR_SET_PDEATHSIG cannot. It learns the groups through a pipe and acts on its EOF.
  bool orphan_watchdog = false;
  EnvLookup lookup = processEnv;  ///< for ${VAR} in exec lines
  /// Receives one human-readable line per event (start, exit, signal, respawn, failure).
  std::function<void(const std::string&)> on_event;
};

/// A snapshot of one command, for status tables and summaries.
struct CommandStatus {
  std::string name;
  std::string group;
  ProcState state = ProcState::kStopped;
  pid_t pid = 0;             ///< leader pid (= process group id); 0 when not running
  int starts = 0;            ///< successful spawns
  int restarts = 0;          ///< automatic respawns after an exit
  int exit_code = -1;        ///< of the last finished run; -1 when killed by a signal or none
  int term_signal = 0;       ///< signal that ended the last run's leader, 0 if none
  bool sigkilled = false;    ///< the last stop needed SIGKILL
  int processes = 0;         ///< live processes in the group at the last sample
  double cpu_percent = 0.0;  ///< [%] of one core, group total over the last sample interval
  double rss_mb = 0.0;       ///< [MB] group resident memory at the last sample
  double max_rss_mb = 0.0;   ///< [MB] largest sample seen
  double cpu_total_s = 0.0;  ///< [s] CPU time of all runs (reaped processes + live sample)
  double uptime_s = 0.0;     ///< [s] of the current run (0 if not running)
  double run_time_s = 0.0;   ///< [s] summed wall time of all runs
  std::string last_error;
};

class ProcessManager {
 public:
  /// @throws std::runtime_error if the log directory cannot be created.
  ProcessManager(Config config, ManagerOptions options = {});
  /// SIGKILLs every group still alive and reaps it: a manager never leaves orphans behind.
  ~ProcessManager();
  ProcessManager(const ProcessManager&) = delete;
  ProcessManager& operator=(const ProcessManager&) = delete;

  const Config& config() const { return config_; }
  std::size_t size() const;

  /// Orders commands of a target to run / stop / restart (see the file comment).
  void start(TargetKind kind, const std::string& name = "");
  void stop(TargetKind kind, const std::string& name = "");
  void restart(TargetKind kind, const std::string& name = "");
  void startIndex(std::size_t i);
  void stopIndex(std::size_t i);
  void restartIndex(std::size_t i);

  /// Reaps exited processes, escalates overdue stops to SIGKILL, respawns. Call often.
  void poll();
  /// Samples CPU and memory of every running group from /proc (about 1 Hz is plenty).
  void sampleUsage();
  /// Sends SIGKILL to every live group now (a second Ctrl-C).
  void killAll();

  ProcState state(std::size_t i) const;
  /// Incremented on every successful spawn of command i.
  int generation(std::size_t i) const;
  /// True when command i is ordered to run (or to be restarted) even if not running right now.
  bool wantsToRun(std::size_t i) const;
  /// Stopped, Exited or Failed, with nothing left in its process group.
  bool isStopped(std::size_t i) const;
  bool allStopped() const;

  std::vector<CommandStatus> status() const;
  /// Seconds since the manager was created.
  double elapsedS() const;
  /// Passes a line to options.on_event, prefixed with the elapsed time.
  void event(const std::string& message) const;
  const std::string& logDir() const { return options_.log_dir; }
  /// Path of command i's log file.
  std::string logPath(std::size_t i) const;

 private:
  struct Proc;
  void spawn(Proc& p, Clock::time_point now);
  void finishRun(Proc& p, Clock::time_point now);
  void reaped(Proc& p, pid_t pid, int wstatus, double cpu_s, Clock::time_point now);
  void sendStop(Proc& p, Clock::time_point now);
  void logLine(const Proc& p, const std::string& line) const;
  void startWatchdog();
  void tellWatchdog(pid_t pgid, bool alive);

  Config config_;
  ManagerOptions options_;
  std::vector<std::unique_ptr<Proc>> procs_;
  Clock::time_point created_;
  int watchdog_fd_ = -1;  // write end of the watchdog's pipe
  pid_t watchdog_pid_ = 0;
};

}  // namespace pcvpc::procman
