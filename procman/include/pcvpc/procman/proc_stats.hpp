#pragma once
/// @file
/// Reading CPU time and resident memory of processes from Linux /proc.

#include <sys/types.h>

#include <optional>
#include <vector>

namespace pcvpc::procman {

/// One process's line of /proc/<pid>/stat (the fields we use) plus statm's resident size.
struct ProcSample {
  pid_t pid = 0;
  pid_t ppid = 0;
  pid_t pgrp = 0;
  char state = '?';     ///< R, S, D, Z, T, ...
  double cpu_s = 0.0;   ///< [s] utime + stime of the process itself (not of waited children)
  double rss_mb = 0.0;  ///< [MB = 2^20 bytes] resident set size from statm
};

/// Reads /proc/<pid>/stat and statm; std::nullopt when the process does not exist.
std::optional<ProcSample> readProc(pid_t pid);

/// Every process currently listed in /proc (zombies included, with state 'Z').
std::vector<ProcSample> readAllProcs();

/// Usage summed over the live (non-zombie) members of one process group.
struct GroupUsage {
  int processes = 0;
  double cpu_s = 0.0;   ///< [s]
  double rss_mb = 0.0;  ///< [MB]
};
GroupUsage groupUsage(const std::vector<ProcSample>& all, pid_t pgid);

/// True if some non-zombie process is in process group `pgid` (reads /proc).
bool groupHasLiveMembers(pid_t pgid);

}  // namespace pcvpc::procman
