#include "pcvpc/procman/proc_stats.hpp"

#include <dirent.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

namespace pcvpc::procman {

namespace {

double ticksPerSecond() {
  static const double kTicks = [] {
    const long t = ::sysconf(_SC_CLK_TCK);
    return t > 0 ? static_cast<double>(t) : 100.0;
  }();
  return kTicks;
}

double pageMb() {
  static const double kPage = [] {
    const long p = ::sysconf(_SC_PAGESIZE);
    return (p > 0 ? static_cast<double>(p) : 4096.0) / (1024.0 * 1024.0);
  }();
  return kPage;
}

bool readSmallFile(const std::string& path, std::string& out) {
  std::FILE* f = std::fopen(path.c_str(), "re");
  if (f == nullptr) return false;
  char buf[1024];
  const std::size_t n = std::fread(buf, 1, sizeof(buf) - 1, f);
  std::fclose(f);
  out.assign(buf, n);
  return n > 0;
}

}  // namespace

std::optional<ProcSample> readProc(pid_t pid) {
  const std::string dir = "/proc/" + std::to_string(pid);
  std::string stat;
  if (!readSmallFile(dir + "/stat", stat)) return std::nullopt;
  // The command name (field 2) is in parentheses and may contain spaces and ')'.
  const std::size_t close = stat.rfind(')');
  if (close == std::string::npos) return std::nullopt;
  std::istringstream rest(stat.substr(close + 1));
  ProcSample s;
  s.pid = pid;
  std::string field;
  // Fields after the name, numbered as in proc(5): 3 state, 4 ppid, 5 pgrp, ..., 14 utime,
  // 15 stime.
  unsigned long long utime = 0, stime = 0;
  for (int n = 3; n <= 15 && (rest >> field); ++n) {
    if (n == 3) s.state = field.empty() ? '?' : field[0];
    if (n == 4) s.ppid = static_cast<pid_t>(std::atol(field.c_str()));
    if (n == 5) s.pgrp = static_cast<pid_t>(std::atol(field.c_str()));
    if (n == 14) utime = std::strtoull(field.c_str(), nullptr, 10);
    if (n == 15) stime = std::strtoull(field.c_str(), nullptr, 10);
  }
  s.cpu_s = static_cast<double>(utime + stime) / ticksPerSecond();
  std::string statm;
  if (readSmallFile(dir + "/statm", statm)) {
    std::istringstream in(statm);
    unsigned long long size = 0, resident = 0;
    if (in >> size >> resident) s.rss_mb = static_cast<double>(resident) * pageMb();
  }
  return s;
}

std::vector<ProcSample> readAllProcs() {
  std::vector<ProcSample> out;
  DIR* d = ::opendir("/proc");
  if (d == nullptr) return out;
  while (const dirent* e = ::readdir(d)) {
    char* end = nullptr;
    const long pid = std::strtol(e->d_name, &end, 10);
    if (end == e->d_name || *end != '\0' || pid <= 0) continue;
    if (auto s = readProc(static_cast<pid_t>(pid))) out.push_back(*s);
  }
  ::closedir(d);
  return out;
}

GroupUsage groupUsage(const std::vector<ProcSample>& all, pid_t pgid) {
  GroupUsage u;
  for (const auto& s : all) {
    if (s.pgrp != pgid || s.state == 'Z' || s.state == 'X') continue;
    ++u.processes;
    u.cpu_s += s.cpu_s;
    u.rss_mb += s.rss_mb;
  }
  return u;
}

bool groupHasLiveMembers(pid_t pgid) {
  if (::kill(-pgid, 0) != 0 && errno == ESRCH) return false;
  // kill() also succeeds for zombies; look closer.
  return groupUsage(readAllProcs(), pgid).processes > 0;
}

}  // namespace pcvpc::procman
