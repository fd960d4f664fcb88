// ProcessManager against real processes: /bin/sh scripts written by the tests. Assertions are on
// process states, signals, files and /proc, never on how long something took.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <csignal>

#include "pcvpc/procman/process_manager.hpp"
#include "test_util.hpp"

namespace pcvpc::procman {
namespace {

using testing::fileExists;
using testing::groupMembers;
using testing::processAlive;
using testing::processGone;
using testing::readFile;
using testing::readPid;
using testing::TempDir;
using testing::writeFile;

using testing::pmdQuote;

std::string cmd(const std::string& name, const std::string& exec, const std::string& extra = "") {
  return "cmd " + pmdQuote(name) + " { exec = " + pmdQuote(exec) + "; " + extra + " }\n";
}

struct Fixture {
  TempDir dir;
  std::vector<std::string> events;
  ManagerOptions options() {
    ManagerOptions o;
    o.log_dir = dir / "logs";
    o.on_event = [this](const std::string& e) { events.push_back(e); };
    return o;
  }
  bool sawEvent(const std::string& part) const {
    for (const auto& e : events) {
      if (e.find(part) != std::string::npos) return true;
    }
    return false;
  }
};

bool waitFor(ProcessManager& m, const std::function<bool()>& pred) {
  return testing::pollUntil([&] { m.poll(); }, pred);
}

TEST(ProcmanManager, StartsEachCommandInItsOwnProcessGroupAndLogsItsOutput) {
  Fixture f;
  const Config c =
      parseConfig(cmd("talker", "sh -c 'echo to-stdout; echo to-stderr >&2; exec sleep 30'",
                      "stop_signal = 15;") +
                  cmd("quiet", "sleep 30", "stop_signal = 15;"));
  ProcessManager m(c, f.options());
  m.start(TargetKind::kEverything);
  ASSERT_EQ(m.state(0), ProcState::kRunning);
  ASSERT_EQ(m.state(1), ProcState::kRunning);
  const auto s = m.status();
  for (const auto& row : s) {
    EXPECT_TRUE(processAlive(row.pid)) << row.name;
    EXPECT_EQ(::getpgid(row.pid), row.pid) << row.name << " is not its own group leader";
  }
  EXPECT_NE(s[0].pid, s[1].pid);
  EXPECT_NE(::getpgid(s[0].pid), ::getpgrp());

  ASSERT_TRUE(waitFor(m, [&] {
    const std::string log = readFile(f.dir / "logs/talker.log");
    return log.find("to-stdout\n") != std::string::npos &&
           log.find("to-stderr\n") != std::string::npos;
  }));
  EXPECT_EQ(m.logPath(0), f.dir / "logs/talker.log");
  EXPECT_TRUE(fileExists(f.dir / "logs/quiet.log"));

  m.stop(TargetKind::kEverything);
  ASSERT_TRUE(waitFor(m, [&] { return m.allStopped(); }));
  for (const auto& row : s) EXPECT_TRUE(processGone(row.pid)) << row.name;
  const auto after = m.status();
  EXPECT_EQ(after[0].state, ProcState::kStopped);
  EXPECT_EQ(after[0].term_signal, SIGTERM);
  EXPECT_FALSE(after[0].sigkilled);
  EXPECT_EQ(after[0].pid, 0);
  EXPECT_NE(readFile(f.dir / "logs/talker.log").find("killed by SIGTERM"), std::string::npos);
}

TEST(ProcmanManager, ExecPrefixAndVariablesReachTheChild) {
  Fixture f;
  ManagerOptions o = f.options();
  o.lookup = [](const std::string& n) -> std::optional<std::string> {
    if (n == "WORDS") return std::string("two words");
    return std::nullopt;
  };
  const std::string out = f.dir / "out.txt";
  const Config c = parseConfig(
      cmd("env", "GREETING=hello sh -c 'echo \"$GREETING|$1|$2\" > " + out + "' sh ${WORDS} last"));
  ProcessManager m(c, o);
  m.startIndex(0);
  ASSERT_TRUE(waitFor(m, [&] { return m.state(0) == ProcState::kExited; }));
  // sh's $1 is the whole expanded value: ${WORDS} was not split into two arguments.
  EXPECT_EQ(readFile(out), "hello|two words|last\n");
  EXPECT_EQ(m.status()[0].exit_code, 0);
}

TEST(ProcmanManager, RespawnsAnAutoRespawnCommandWithGrowingBackoff) {
  Fixture f;
  ManagerOptions o = f.options();
  o.respawn_initial_s = 0.1;
  o.respawn_max_s = 0.4;
  const std::string count = f.dir / "runs.txt";
  const Config c = parseConfig(
      cmd("crasher", "sh -c 'echo run >> " + count + "; exit 3'", "auto_respawn = \"true\";"));
  ProcessManager m(c, o);
  m.startIndex(0);
  ASSERT_TRUE(waitFor(m, [&] { return m.status()[0].restarts >= 4; }));
  const CommandStatus s = m.status()[0];
  EXPECT_EQ(s.exit_code, 3);
  EXPECT_GE(s.starts, 5);
  // Every run really happened: one line per start.
  ASSERT_TRUE(waitFor(m, [&] {
    const std::string runs = readFile(count);
    return static_cast<int>(std::count(runs.begin(), runs.end(), '\n')) >= 4;
  }));
  // Back-off 0.1 → 0.2 → 0.4 → 0.4 (capped), in that order.
  std::vector<std::string> delays;
  for (const auto& e : f.events) {
    const auto at = e.find("respawning in ");
    if (at != std::string::npos) delays.push_back(e.substr(at + 14));
  }
  ASSERT_GE(delays.size(), 4u);
  EXPECT_EQ(std::vector<std::string>(delays.begin(), delays.begin() + 4),
            (std::vector<std::string>{"0.1 s", "0.2 s", "0.4 s", "0.4 s"}));

  // An ordered stop ends the cycle: no further runs.
  m.stopIndex(0);
  ASSERT_TRUE(waitFor(m, [&] { return m.isStopped(0); }));
  EXPECT_EQ(m.state(0), ProcState::kStopped);
  const int starts = m.status()[0].starts;
  for (int i = 0; i < 30; ++i) {
    m.poll();
    ::usleep(10000);
  }
  EXPECT_EQ(m.status()[0].starts, starts);
  EXPECT_EQ(m.state(0), ProcState::kStopped);
}

TEST(ProcmanManager, BackoffResetsAfterALongEnoughRun) {
  Fixture f;
  ManagerOptions o = f.options();
  o.respawn_initial_s = 0.05;
  o.respawn_reset_after_s = 0.0;  // every run counts as long enough
  const Config c = parseConfig(cmd("crasher", "sh -c 'exit 1'", "auto_respawn = \"true\";"));
  ProcessManager m(c, o);
  m.startIndex(0);
  ASSERT_TRUE(waitFor(m, [&] { return m.status()[0].restarts >= 3; }));
  int respawn_events = 0;
  for (const auto& e : f.events) {
    if (e.find("respawning in ") == std::string::npos) continue;
    ++respawn_events;
    EXPECT_NE(e.find("respawning in 0.1 s"), std::string::npos) << e;  // 0.05 printed as 0.1
  }
  EXPECT_GE(respawn_events, 3);
}

TEST(ProcmanManager, CommandWithoutAutoRespawnStaysExited) {
  Fixture f;
  const Config c = parseConfig(cmd("once", "sh -c 'exit 7'"));
  ProcessManager m(c, f.options());
  m.startIndex(0);
  ASSERT_TRUE(waitFor(m, [&] { return m.isStopped(0); }));
  EXPECT_EQ(m.state(0), ProcState::kExited);
  EXPECT_EQ(m.status()[0].exit_code, 7);
  EXPECT_EQ(m.status()[0].restarts, 0);
  EXPECT_FALSE(m.wantsToRun(0));
}

TEST(ProcmanManager, StopSendsStopSignalThenSigkillAfterStopTimeAllowed) {
  Fixture f;
  // Traps SIGTERM (recording it) and keeps going; its sleep children die of SIGTERM and are
  // replaced, so only SIGKILL ends the group.
  const std::string script = f.dir / "stubborn.sh";
  writeFile(script,
            "trap 'echo got-TERM >> \"$1/trace\"' TERM\n"
            "echo $$ > \"$1/stubborn.pid\"\n"
            "while :; do sleep 0.05; done\n");
  const Config c = parseConfig(cmd("stubborn", "/bin/sh " + script + " " + f.dir.path(),
                                   "stop_signal = 15; stop_time_allowed = 1;"));
  ProcessManager m(c, f.options());
  m.startIndex(0);
  ASSERT_TRUE(waitFor(m, [&] { return readPid(f.dir / "stubborn.pid") != 0; }));
  const pid_t pid = m.status()[0].pid;
  ASSERT_EQ(readPid(f.dir / "stubborn.pid"), pid);

  m.stopIndex(0);
  EXPECT_EQ(m.state(0), ProcState::kStopping);
  // SIGKILL is only ever sent from poll(); without polling, the process must survive SIGTERM.
  ASSERT_TRUE(testing::pollUntil([] {}, [&] { return fileExists(f.dir / "trace"); }));
  EXPECT_TRUE(processAlive(pid));
  EXPECT_EQ(m.state(0), ProcState::kStopping);

  ASSERT_TRUE(waitFor(m, [&] { return m.isStopped(0); }));
  const CommandStatus s = m.status()[0];
  EXPECT_EQ(s.state, ProcState::kStopped);
  EXPECT_EQ(s.term_signal, SIGKILL);
  EXPECT_TRUE(s.sigkilled);
  EXPECT_NE(readFile(f.dir / "trace").find("got-TERM"), std::string::npos);
  EXPECT_TRUE(processGone(pid));
  EXPECT_TRUE(groupMembers(pid).empty());
  EXPECT_TRUE(f.sawEvent("sent SIGKILL to process group " + std::to_string(pid)));
}

// tree.sh DIR: a leader with a child, and a grandchild under a second shell.
void writeTreeScript(const std::string& path) {
  writeFile(path,
            "sleep 60 & echo $! > \"$1/a.pid\"\n"
            "sh -c 'sleep 61 & echo $! > \"$1/b.pid\"; wait' inner \"$1\" &\n"
            "echo $! > \"$1/c.pid\"\n"
            "echo $$ > \"$1/leader.pid\"\n"
            "wait\n");
}

std::vector<pid_t> waitForTreePids(ProcessManager& m, const TempDir& dir) {
  std::vector<pid_t> pids;
  const bool ok = waitFor(m, [&] {
    pids.clear();
    for (const char* f : {"leader.pid", "a.pid", "b.pid", "c.pid"}) {
      const pid_t p = readPid(dir / f);
      if (p == 0 || !processAlive(p)) return false;
      pids.push_back(p);
    }
    return true;
  });
  EXPECT_TRUE(ok) << "the tree did not come up";
  return pids;
}

TEST(ProcmanManager, StoppingATreeLeavesNoOrphans) {
  Fixture f;
  writeTreeScript(f.dir / "tree.sh");
  const Config c = parseConfig(
      cmd("tree", "/bin/sh " + (f.dir / "tree.sh") + " " + f.dir.path(), "stop_signal = 15;"));
  ProcessManager m(c, f.options());
  m.startIndex(0);
  const std::vector<pid_t> pids = waitForTreePids(m, f.dir);
  ASSERT_EQ(pids.size(), 4u);
  const pid_t leader = m.status()[0].pid;
  EXPECT_EQ(pids[0], leader);
  for (pid_t p : pids) EXPECT_EQ(::getpgid(p), leader);

  m.stopIndex(0);
  ASSERT_TRUE(waitFor(m, [&] { return m.isStopped(0); }));
  for (pid_t p : pids) EXPECT_TRUE(processGone(p)) << "pid " << p << " survived";
  EXPECT_TRUE(groupMembers(leader).empty());
  EXPECT_FALSE(m.status()[0].sigkilled);  // SIGTERM sufficed
}

TEST(ProcmanManager, LeaderExitingOnItsOwnTakesItsChildrenWithIt) {
  Fixture f;
  // The background sleep ignores SIGINT (POSIX sh does that for async lists), so with the default
  // stop_signal SIGINT it only goes down with the SIGKILL after stop_time_allowed.
  const std::string script = f.dir / "leaver.sh";
  writeFile(script, "sleep 60 & echo $! > \"$1/orphan.pid\"\nexit 0\n");
  const Config c = parseConfig(
      cmd("leaver", "/bin/sh " + script + " " + f.dir.path(), "stop_time_allowed = 1;"));
  ProcessManager m(c, f.options());
  m.startIndex(0);
  ASSERT_TRUE(waitFor(m, [&] { return m.isStopped(0); }));
  const pid_t orphan = readPid(f.dir / "orphan.pid");
  ASSERT_NE(orphan, 0);
  EXPECT_TRUE(processGone(orphan));
  EXPECT_EQ(m.state(0), ProcState::kExited);
  EXPECT_EQ(m.status()[0].exit_code, 0);
}

TEST(ProcmanManager, DestructorLeavesNoOrphans) {
  Fixture f;
  writeTreeScript(f.dir / "tree.sh");
  std::vector<pid_t> pids;
  {
    const Config c =
        parseConfig(cmd("tree", "/bin/sh " + (f.dir / "tree.sh") + " " + f.dir.path()));
    ProcessManager m(c, f.options());
    m.startIndex(0);
    pids = waitForTreePids(m, f.dir);
  }
  ASSERT_EQ(pids.size(), 4u);
  for (pid_t p : pids) EXPECT_TRUE(processGone(p)) << "pid " << p << " survived";
}

TEST(ProcmanManager, RestartReplacesTheProcess) {
  Fixture f;
  const Config c = parseConfig(cmd("s", "sleep 30", "stop_signal = 15;"));
  ProcessManager m(c, f.options());
  m.startIndex(0);
  const pid_t first = m.status()[0].pid;
  ASSERT_TRUE(processAlive(first));
  m.restartIndex(0);
  ASSERT_TRUE(waitFor(m, [&] { return m.generation(0) == 2; }));
  EXPECT_EQ(m.state(0), ProcState::kRunning);
  const pid_t second = m.status()[0].pid;
  EXPECT_NE(second, first);
  EXPECT_TRUE(processGone(first));
  EXPECT_TRUE(processAlive(second));
  EXPECT_EQ(m.status()[0].restarts, 0);  // ordered, not a crash respawn
}

TEST(ProcmanManager, CommandsThatCannotStartAreFailed) {
  Fixture f;
  const std::string garbage = f.dir / "garbage";
  writeFile(garbage, "this is not a program\n");  // no #!: execve() gives ENOEXEC
  ::chmod(garbage.c_str(), 0755);
  const Config c = parseConfig(
      cmd("missing", "/nonexistent/prog --flag") + cmd("unknown", "no_such_program_pcvpc") +
      cmd("undefined", "${PCVPC_TEST_SURELY_UNDEFINED}/prog") + cmd("noexec", garbage));
  ProcessManager m(c, f.options());
  m.start(TargetKind::kEverything);
  const auto s = m.status();
  for (const auto& row : s) {
    EXPECT_EQ(row.state, ProcState::kFailed) << row.name;
    EXPECT_EQ(row.pid, 0) << row.name;
  }
  EXPECT_NE(s[0].last_error.find("/nonexistent/prog"), std::string::npos) << s[0].last_error;
  EXPECT_NE(s[1].last_error.find("command not found"), std::string::npos) << s[1].last_error;
  EXPECT_NE(s[2].last_error.find("${PCVPC_TEST_SURELY_UNDEFINED}"), std::string::npos);
  EXPECT_NE(s[3].last_error.find("Exec format error"), std::string::npos) << s[3].last_error;
  EXPECT_TRUE(m.allStopped());
  EXPECT_NE(readFile(m.logPath(2)).find("cannot start"), std::string::npos);
}

// /proc/<pid>/status VmRSS, an independent reading of resident memory [MB].
double vmRssMb(pid_t pid) {
  std::istringstream in(readFile("/proc/" + std::to_string(pid) + "/status"));
  std::string key;
  while (in >> key) {
    if (key == "VmRSS:") {
      double kb = 0;
      in >> kb;
      return kb / 1024.0;
    }
  }
  return -1.0;
}

TEST(ProcmanManager, SamplesCpuAndMemoryOfTheProcessGroup) {
  Fixture f;
  const Config c = parseConfig(cmd("busy", "sh -c 'while :; do :; done'", "stop_signal = 15;"));
  ProcessManager m(c, f.options());
  m.startIndex(0);
  const pid_t pid = m.status()[0].pid;
  m.sampleUsage();
  // Let it accumulate a measurable amount of CPU time (10 ms at 100 Hz ticks).
  ASSERT_TRUE(testing::pollUntil([] {},
                                 [&] {
                                   const auto p =
                                       readFile("/proc/" + std::to_string(pid) + "/stat");
                                   std::istringstream rest(p.substr(p.rfind(')') + 2));
                                   std::string field;
                                   long long ticks = 0;
                                   for (int n = 3; n <= 15 && (rest >> field); ++n) {
                                     if (n == 14 || n == 15) ticks += std::stoll(field);
                                   }
                                   return ticks >= 3;
                                 }));
  m.sampleUsage();
  const CommandStatus s = m.status()[0];
  EXPECT_EQ(s.processes, 1);
  EXPECT_GT(s.cpu_percent, 0.0);
  EXPECT_LE(s.cpu_percent, 200.0);  // one process: a core, plus tick quantisation
  EXPECT_GT(s.cpu_total_s, 0.0);
  const double oracle = vmRssMb(pid);
  ASSERT_GT(oracle, 0.0);
  EXPECT_NEAR(s.rss_mb, oracle, 0.25 * oracle + 0.1);
  EXPECT_GE(s.max_rss_mb, s.rss_mb);
  m.stopIndex(0);
  ASSERT_TRUE(waitFor(m, [&] { return m.isStopped(0); }));
  // After the run, CPU time comes from the reaped rusage and does not vanish.
  EXPECT_GE(m.status()[0].cpu_total_s, 0.02);
}

}  // namespace
}  // namespace pcvpc::procman
