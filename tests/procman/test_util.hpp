#pragma once
// Helpers shared by the procman tests: a scratch directory, file I/O, polling with a generous
// deadline, and process liveness checks from /proc.
#include <signal.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace pcvpc::procman::testing {

class TempDir {
 public:
  TempDir() {
    std::string tmpl = "/tmp/procman_test_XXXXXX";
    path_ = ::mkdtemp(tmpl.data()) != nullptr ? tmpl : "/tmp";
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

/// A .pmd string literal (quotes and backslashes escaped), written out independently of the
/// parser's own formatting.
inline std::string pmdQuote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

inline void writeFile(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

inline std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline bool fileExists(const std::string& path) { return std::filesystem::exists(path); }

/// Reads a pid written by a test script (`echo $! > file`); 0 when missing or incomplete.
inline pid_t readPid(const std::string& path) {
  std::ifstream in(path);
  long pid = 0;
  if (!(in >> pid)) return 0;
  return static_cast<pid_t>(pid);
}

/// Calls `step()` then tests `pred()` every 10 ms until it holds or `timeout_s` passes. The
/// deadline is only a hang guard: it is far longer than any expected wait on a loaded machine.
template <class Step, class Pred>
bool pollUntil(Step step, Pred pred, double timeout_s = 15.0) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<int>(timeout_s * 1000));
  while (std::chrono::steady_clock::now() < deadline) {
    step();
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  step();
  return pred();
}

/// The state letter of /proc/<pid>/stat, or 0 when the process does not exist.
inline char procState(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close = s.rfind(')');
  if (close == std::string::npos || close + 2 >= s.size()) return 0;
  return s[close + 2];
}

/// True if the process exists and is not a zombie.
inline bool processAlive(pid_t pid) {
  if (pid <= 0) return false;
  if (::kill(pid, 0) != 0 && errno == ESRCH) return false;
  const char st = procState(pid);
  return st != 0 && st != 'Z' && st != 'X';
}

/// True if the pid no longer exists at all (not even as a zombie).
inline bool processGone(pid_t pid) { return ::kill(pid, 0) != 0 && errno == ESRCH; }

/// Pids of every process whose process group is `pgid` (zombies included).
inline std::vector<pid_t> groupMembers(pid_t pgid) {
  std::vector<pid_t> out;
  for (const auto& e : std::filesystem::directory_iterator("/proc")) {
    const std::string name = e.path().filename();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(e.path() / "stat");
    std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto close = s.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(s.substr(close + 1));
    std::string state;
    long ppid = 0, pgrp = 0;
    if (rest >> state >> ppid >> pgrp && pgrp == pgid) out.push_back(std::stoi(name));
  }
  return out;
}

}  // namespace pcvpc::procman::testing
