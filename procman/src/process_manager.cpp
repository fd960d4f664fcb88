#include "pcvpc/procman/process_manager.hpp"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <stdexcept>

#include "pcvpc/procman/proc_stats.hpp"

extern char** environ;

namespace pcvpc::procman {

namespace {

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }
Clock::duration fromSeconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

std::string signalName(int sig) {
  const char* abbrev = sigabbrev_np(sig);
  return abbrev != nullptr ? std::string("SIG") + abbrev : "signal " + std::to_string(sig);
}

std::string sanitizeFileName(const std::string& name) {
  std::string out;
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '-' || c == '_';
    out += ok ? c : '_';
  }
  if (out.empty() || out[0] == '.') out.insert(out.begin(), '_');
  return out;
}

void makeDirs(const std::string& path) {
  std::string partial;
  std::size_t pos = 0;
  while (pos != std::string::npos) {
    pos = path.find('/', pos + 1);
    partial = path.substr(0, pos);
    if (partial.empty()) continue;
    if (::mkdir(partial.c_str(), 0755) != 0 && errno != EEXIST) {
      throw std::runtime_error("cannot create log directory " + partial + ": " +
                               std::strerror(errno));
    }
  }
}

std::string wallClockText() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  ::localtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%d %H:%M:%S", &tm);
  return buf;
}

double rusageCpuS(const rusage& ru) {
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

}  // namespace

const char* stateName(ProcState s) {
  switch (s) {
    case ProcState::kStopped:
      return "stopped";
    case ProcState::kRunning:
      return "running";
    case ProcState::kStopping:
      return "stopping";
    case ProcState::kExited:
      return "exited";
    case ProcState::kRespawnWait:
      return "respawn-wait";
    case ProcState::kFailed:
      break;
  }
  return "failed";
}

struct ProcessManager::Proc {
  CommandSpec spec;
  std::string log_path;
  ProcState state = ProcState::kStopped;
  bool want_running = false;
  bool restart_pending = false;
  pid_t pid = 0;  // leader pid = pgid of the current run; 0 when no run is active
  bool leader_alive = false;
  bool ordered_stop = false;  // the current Stopping was ordered (vs. draining after an exit)
  bool sigkill_sent = false;
  Clock::time_point started{};
  Clock::time_point stop_deadline{};
  Clock::time_point respawn_at{};
  double backoff_s = 0.0;
  int generation = 0;
  int restarts = 0;
  int exit_code = -1;
  int term_signal = 0;
  bool sigkilled = false;
  double cpu_reaped_s = 0.0;  // rusage of reaped processes, all runs
  double run_time_done_s = 0.0;
  // Usage sampling.
  int processes = 0;
  double live_cpu_s = 0.0;  // group CPU at the last sample
  Clock::time_point sampled{};
  double cpu_percent = 0.0;
  double rss_mb = 0.0;
  double max_rss_mb = 0.0;
  std::string last_error;
};

ProcessManager::ProcessManager(Config config, ManagerOptions options)
    : config_(std::move(config)), options_(std::move(options)), created_(Clock::now()) {
  if (options_.log_dir.empty()) options_.log_dir = ".";
  makeDirs(options_.log_dir);
  if (options_.become_subreaper) ::prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0);
  if (options_.orphan_watchdog) startWatchdog();
  for (const CommandSpec& spec : config_.commands) {
    auto p = std::make_unique<Proc>();
    p->spec = spec;
    p->log_path = options_.log_dir + "/" + sanitizeFileName(spec.name) + ".log";
    p->backoff_s = options_.respawn_initial_s;
    procs_.push_back(std::move(p));
  }
}

ProcessManager::~ProcessManager() {
  killAll();
  // Reap what we killed; SIGKILL cannot be caught, so this ends quickly (bounded anyway).
  const Clock::time_point give_up = Clock::now() + std::chrono::seconds(5);
  while (!allStopped() && Clock::now() < give_up) {
    poll();
    ::usleep(5000);
  }
  if (watchdog_fd_ >= 0) {
    ::close(watchdog_fd_);  // EOF: the watchdog kills whatever is left (nothing, normally), exits
    int ws = 0;
    ::waitpid(watchdog_pid_, &ws, 0);
  }
}

void ProcessManager::startWatchdog() {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) return;
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return;
  }
  if (pid == 0) {
    // Watchdog: outlives the launcher on purpose; Ctrl-C to the terminal's group must not
    // take it down before the launcher's groups are gone.
    ::close(fds[1]);
    ::prctl(PR_SET_NAME, "procman-watch", 0, 0, 0);
    std::signal(SIGINT, SIG_IGN);
    std::signal(SIGTERM, SIG_IGN);
    std::signal(SIGHUP, SIG_IGN);
    std::signal(SIGPIPE, SIG_IGN);
    const int null_fd = ::open("/dev/null", O_RDWR);
    if (null_fd >= 0) {
      ::dup2(null_fd, STDIN_FILENO);
      ::dup2(null_fd, STDOUT_FILENO);
      ::dup2(null_fd, STDERR_FILENO);
    }
    std::vector<pid_t> groups;
    for (;;) {
      int32_t v = 0;
      const ssize_t n = ::read(fds[0], &v, sizeof(v));
      if (n < 0 && errno == EINTR) continue;
      if (n != static_cast<ssize_t>(sizeof(v))) break;
      if (v > 0) {
        groups.push_back(v);
      } else {
        groups.erase(std::remove(groups.begin(), groups.end(), -v), groups.end());
      }
    }
    for (pid_t g : groups) ::kill(-g, SIGKILL);
    ::_exit(0);
  }
  ::close(fds[0]);
  watchdog_fd_ = fds[1];
  watchdog_pid_ = pid;
}

void ProcessManager::tellWatchdog(pid_t pgid, bool alive) {
  if (watchdog_fd_ < 0) return;
  const int32_t v = alive ? pgid : -pgid;
  const ssize_t n = ::write(watchdog_fd_, &v, sizeof(v));  // <= PIPE_BUF: atomic
  (void)n;
}

std::size_t ProcessManager::size() const { return procs_.size(); }

double ProcessManager::elapsedS() const { return seconds(Clock::now() - created_); }

void ProcessManager::event(const std::string& message) const {
  if (!options_.on_event) return;
  char stamp[32];
  std::snprintf(stamp, sizeof(stamp), "[%8.3f s] ", elapsedS());
  options_.on_event(stamp + message);
}

std::string ProcessManager::logPath(std::size_t i) const { return procs_.at(i)->log_path; }

void ProcessManager::logLine(const Proc& p, const std::string& line) const {
  const int fd = ::open(p.log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) return;
  const std::string text = "==== pcvpc_procman " + wallClockText() + ": " + line + " ====\n";
  const ssize_t n = ::write(fd, text.data(), text.size());
  (void)n;
  ::close(fd);
}

void ProcessManager::spawn(Proc& p, Clock::time_point now) {
  p.last_error.clear();
  ExecLine line;
  std::string program;
  std::vector<std::string> env;
  try {
    line = parseExecLine(p.spec.exec, options_.lookup);
    std::vector<std::string> base;
    for (char** e = environ; e != nullptr && *e != nullptr; ++e) base.emplace_back(*e);
    env = childEnvironment(base, line);
    std::string path_value = "/usr/local/bin:/usr/bin:/bin";
    for (const auto& e : env) {
      if (e.compare(0, 5, "PATH=") == 0) path_value = e.substr(5);
    }
    program = resolveProgram(line.argv[0], path_value);
  } catch (const ExecError& e) {
    p.state = ProcState::kFailed;
    p.want_running = false;
    p.last_error = e.what();
    event(p.spec.name + ": cannot start: " + p.last_error);
    logLine(p, "cannot start: " + p.last_error);
    return;
  }

  const int log_fd = ::open(p.log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  const int null_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  int status_pipe[2] = {-1, -1};
  if (log_fd < 0 || null_fd < 0 || ::pipe2(status_pipe, O_CLOEXEC) != 0) {
    p.state = ProcState::kFailed;
    p.want_running = false;
    p.last_error = std::string("cannot open log file or pipe: ") + std::strerror(errno);
    event(p.spec.name + ": " + p.last_error);
    if (log_fd >= 0) ::close(log_fd);
    if (null_fd >= 0) ::close(null_fd);
    return;
  }
  std::string header = "start:";
  for (const auto& [k, v] : line.env) header += " " + k + "=" + v;
  for (const auto& a : line.argv) header += " " + a;
  logLine(p, header);

  // Everything the child needs is prepared before fork(): after it, only async-signal-safe calls.
  std::vector<char*> argv;
  for (auto& a : line.argv) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::vector<char*> envp;
  for (auto& e : env) envp.push_back(e.data());
  envp.push_back(nullptr);
  const pid_t parent = ::getpid();

  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL, 0, 0, 0);
    if (::getppid() != parent) ::_exit(127);  // the launcher died before prctl took effect
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    for (int s = 1; s < NSIG; ++s) ::sigaction(s, &dfl, nullptr);
    ::dup2(null_fd, STDIN_FILENO);
    ::dup2(log_fd, STDOUT_FILENO);
    ::dup2(log_fd, STDERR_FILENO);
    ::execve(program.c_str(), argv.data(), envp.data());
    const int err = errno;
    const ssize_t n = ::write(status_pipe[1], &err, sizeof(err));
    (void)n;
    ::_exit(127);
  }
  ::close(status_pipe[1]);
  ::close(null_fd);
  ::close(log_fd);
  if (pid < 0) {
    ::close(status_pipe[0]);
    p.state = ProcState::kFailed;
    p.want_running = false;
    p.last_error = std::string("fork failed: ") + std::strerror(errno);
    event(p.spec.name + ": " + p.last_error);
    return;
  }
  ::setpgid(pid, pid);  // also done by the child; whichever runs first wins, both agree
  tellWatchdog(pid, true);
  int child_errno = 0;
  ssize_t n;
  do {
    n = ::read(status_pipe[0], &child_errno, sizeof(child_errno));
  } while (n < 0 && errno == EINTR);
  ::close(status_pipe[0]);
  if (n == static_cast<ssize_t>(sizeof(child_errno))) {
    int ws = 0;
    ::waitpid(pid, &ws, 0);
    tellWatchdog(pid, false);
    p.state = ProcState::kFailed;
    p.want_running = false;
    p.last_error = "exec " + program + " failed: " + std::strerror(child_errno);
    event(p.spec.name + ": " + p.last_error);
    logLine(p, p.last_error);
    return;
  }
  p.pid = pid;
  p.leader_alive = true;
  p.ordered_stop = false;
  p.sigkill_sent = false;
  p.sigkilled = false;
  p.started = now;
  p.state = ProcState::kRunning;  // exit_code / term_signal keep describing the previous run
  p.processes = 1;
  p.live_cpu_s = 0.0;
  p.sampled = now;
  p.cpu_percent = 0.0;
  p.rss_mb = 0.0;
  ++p.generation;
  event(p.spec.name + ": started, pid " + std::to_string(pid));
}

void ProcessManager::sendStop(Proc& p, Clock::time_point now) {
  p.ordered_stop = true;
  if (p.state == ProcState::kStopping) return;  // already on its way down; keep the deadline
  ::kill(-p.pid, p.spec.stop_signal);
  p.state = ProcState::kStopping;
  p.stop_deadline = now + std::chrono::seconds(p.spec.stop_time_allowed_s);
  event(p.spec.name + ": sent " + signalName(p.spec.stop_signal) + " to process group " +
        std::to_string(p.pid));
}

void ProcessManager::startIndex(std::size_t i) {
  Proc& p = *procs_.at(i);
  const Clock::time_point now = Clock::now();
  p.want_running = true;
  switch (p.state) {
    case ProcState::kStopped:
    case ProcState::kExited:
    case ProcState::kFailed:
    case ProcState::kRespawnWait:
      p.backoff_s = options_.respawn_initial_s;
      spawn(p, now);
      break;
    case ProcState::kStopping:
      p.restart_pending = true;
      break;
    case ProcState::kRunning:
      break;
  }
}

void ProcessManager::stopIndex(std::size_t i) {
  Proc& p = *procs_.at(i);
  p.want_running = false;
  p.restart_pending = false;
  switch (p.state) {
    case ProcState::kRespawnWait:
      p.state = ProcState::kStopped;
      event(p.spec.name + ": respawn cancelled");
      break;
    case ProcState::kRunning:
    case ProcState::kStopping:
      sendStop(p, Clock::now());
      break;
    default:
      break;
  }
}

void ProcessManager::restartIndex(std::size_t i) {
  Proc& p = *procs_.at(i);
  if (p.state == ProcState::kRunning || p.state == ProcState::kStopping) {
    stopIndex(i);
    p.want_running = true;
    p.restart_pending = true;
  } else {
    startIndex(i);
  }
}

void ProcessManager::start(TargetKind kind, const std::string& name) {
  for (std::size_t i : config_.commandsIn(kind, name)) startIndex(i);
}
void ProcessManager::stop(TargetKind kind, const std::string& name) {
  for (std::size_t i : config_.commandsIn(kind, name)) stopIndex(i);
}
void ProcessManager::restart(TargetKind kind, const std::string& name) {
  for (std::size_t i : config_.commandsIn(kind, name)) restartIndex(i);
}

void ProcessManager::reaped(Proc& p, pid_t pid, int wstatus, double cpu_s, Clock::time_point now) {
  p.cpu_reaped_s += cpu_s;
  if (pid != p.pid || !p.leader_alive) return;  // a descendant of the command
  p.leader_alive = false;
  std::string how;
  if (WIFEXITED(wstatus)) {
    p.exit_code = WEXITSTATUS(wstatus);
    p.term_signal = 0;
    how = "exited with code " + std::to_string(p.exit_code);
  } else if (WIFSIGNALED(wstatus)) {
    p.exit_code = -1;
    p.term_signal = WTERMSIG(wstatus);
    how = "killed by " + signalName(p.term_signal);
  }
  char up[32];
  std::snprintf(up, sizeof(up), " after %.1f s", seconds(now - p.started));
  event(p.spec.name + ": pid " + std::to_string(pid) + " " + how + up);
  logLine(p, "pid " + std::to_string(pid) + " " + how + up);
  if (p.state == ProcState::kRunning) {
    // Exited on its own: whatever it left in its group goes down the same way as on a stop.
    p.state = ProcState::kStopping;
    p.ordered_stop = false;
    p.stop_deadline = now + std::chrono::seconds(p.spec.stop_time_allowed_s);
    ::kill(-p.pid, p.spec.stop_signal);
  }
}

void ProcessManager::finishRun(Proc& p, Clock::time_point now) {
  // Nothing in the group is alive; reap the zombies that are our children (as subreaper) before
  // forgetting the group.
  for (;;) {
    int ws = 0;
    rusage ru{};
    if (::wait4(-p.pid, &ws, WNOHANG, &ru) <= 0) break;
    p.cpu_reaped_s += rusageCpuS(ru);
  }
  tellWatchdog(p.pid, false);
  const double ran_s = seconds(now - p.started);
  p.run_time_done_s += ran_s;
  p.pid = 0;
  p.processes = 0;
  p.cpu_percent = 0.0;
  p.rss_mb = 0.0;
  p.live_cpu_s = 0.0;
  if (p.restart_pending) {
    p.restart_pending = false;
    p.want_running = true;
    p.state = ProcState::kStopped;
    p.backoff_s = options_.respawn_initial_s;
    spawn(p, now);
    return;
  }
  if (p.ordered_stop || !p.want_running) {
    p.state = ProcState::kStopped;
    p.want_running = false;
    return;
  }
  if (p.spec.auto_respawn) {
    if (ran_s >= options_.respawn_reset_after_s) p.backoff_s = options_.respawn_initial_s;
    p.respawn_at = now + fromSeconds(p.backoff_s);
    char msg[64];
    std::snprintf(msg, sizeof(msg), ": respawning in %.1f s", p.backoff_s);
    event(p.spec.name + msg);
    p.backoff_s = std::min(2.0 * p.backoff_s, options_.respawn_max_s);
    p.state = ProcState::kRespawnWait;
  } else {
    p.state = ProcState::kExited;
    p.want_running = false;
  }
}

void ProcessManager::poll() {
  const Clock::time_point now = Clock::now();
  for (auto& pp : procs_) {
    Proc& p = *pp;
    if (p.pid == 0) continue;
    // Reap the leader and (as subreaper) orphaned members of this process group.
    for (;;) {
      int ws = 0;
      rusage ru{};
      const pid_t r = ::wait4(-p.pid, &ws, WNOHANG, &ru);
      if (r <= 0) break;
      reaped(p, r, ws, rusageCpuS(ru), now);
    }
  }
  if (options_.reap_any_child) {
    for (;;) {
      int ws = 0;
      rusage ru{};
      const pid_t r = ::wait4(-1, &ws, WNOHANG, &ru);
      if (r <= 0) break;
      for (auto& pp : procs_) {
        if (pp->pid == r) reaped(*pp, r, ws, rusageCpuS(ru), now);
      }
    }
  }
  for (auto& pp : procs_) {
    Proc& p = *pp;
    if (p.state == ProcState::kStopping) {
      if (!p.sigkill_sent && now >= p.stop_deadline) {
        ::kill(-p.pid, SIGKILL);
        p.sigkill_sent = true;
        p.sigkilled = true;
        event(p.spec.name + ": still alive after " + std::to_string(p.spec.stop_time_allowed_s) +
              " s, sent SIGKILL to process group " + std::to_string(p.pid));
      }
      if (!p.leader_alive && !groupHasLiveMembers(p.pid)) finishRun(p, now);
    } else if (p.state == ProcState::kRespawnWait && p.want_running && now >= p.respawn_at) {
      ++p.restarts;
      spawn(p, now);
    }
  }
}

void ProcessManager::sampleUsage() {
  const Clock::time_point now = Clock::now();
  bool any = false;
  for (const auto& p : procs_) any = any || p->pid != 0;
  if (!any) return;
  const std::vector<ProcSample> all = readAllProcs();
  for (auto& pp : procs_) {
    Proc& p = *pp;
    if (p.pid == 0) continue;
    const GroupUsage u = groupUsage(all, p.pid);
    const double dt = seconds(now - p.sampled);
    if (dt > 1e-3) p.cpu_percent = std::max(0.0, 100.0 * (u.cpu_s - p.live_cpu_s) / dt);
    p.live_cpu_s = u.cpu_s;
    p.sampled = now;
    p.processes = u.processes;
    p.rss_mb = u.rss_mb;
    p.max_rss_mb = std::max(p.max_rss_mb, u.rss_mb);
  }
}

void ProcessManager::killAll() {
  for (auto& pp : procs_) {
    Proc& p = *pp;
    p.want_running = false;
    p.restart_pending = false;
    if (p.state == ProcState::kRespawnWait) p.state = ProcState::kStopped;
    if (p.pid == 0) continue;
    ::kill(-p.pid, SIGKILL);
    if (p.state == ProcState::kRunning) p.stop_deadline = Clock::now();
    p.state = ProcState::kStopping;
    p.ordered_stop = true;
    p.sigkill_sent = true;
    p.sigkilled = true;
  }
}

ProcState ProcessManager::state(std::size_t i) const { return procs_.at(i)->state; }
int ProcessManager::generation(std::size_t i) const { return procs_.at(i)->generation; }
bool ProcessManager::wantsToRun(std::size_t i) const {
  return procs_.at(i)->want_running || procs_.at(i)->restart_pending;
}

bool ProcessManager::isStopped(std::size_t i) const {
  const ProcState s = procs_.at(i)->state;
  return s == ProcState::kStopped || s == ProcState::kExited || s == ProcState::kFailed;
}

bool ProcessManager::allStopped() const {
  for (std::size_t i = 0; i < procs_.size(); ++i) {
    if (!isStopped(i)) return false;
  }
  return true;
}

std::vector<CommandStatus> ProcessManager::status() const {
  const Clock::time_point now = Clock::now();
  std::vector<CommandStatus> rows;
  for (const auto& pp : procs_) {
    const Proc& p = *pp;
    CommandStatus s;
    s.name = p.spec.name;
    s.group = p.spec.group;
    s.state = p.state;
    s.pid = p.pid;
    s.starts = p.generation;
    s.restarts = p.restarts;
    s.exit_code = p.exit_code;
    s.term_signal = p.term_signal;
    s.sigkilled = p.sigkilled;
    s.processes = p.processes;
    s.cpu_percent = p.cpu_percent;
    s.rss_mb = p.rss_mb;
    s.max_rss_mb = p.max_rss_mb;
    s.cpu_total_s = p.cpu_reaped_s + p.live_cpu_s;
    s.uptime_s = p.pid != 0 ? seconds(now - p.started) : 0.0;
    s.run_time_s = p.run_time_done_s + s.uptime_s;
    s.last_error = p.last_error;
    rows.push_back(std::move(s));
  }
  return rows;
}

}  // namespace pcvpc::procman
