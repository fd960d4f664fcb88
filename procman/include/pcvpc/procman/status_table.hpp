#pragma once
/// @file
/// Rendering of the launcher's live status table and its JSON summary.

#include <ostream>
#include <string>
#include <vector>

#include "pcvpc/procman/process_manager.hpp"

namespace pcvpc::procman {

/// Fixed-width table: NAME GROUP PID STATE RESTARTS CPU% RSS_MB UPTIME_S LAST_EXIT, one line per
/// command, each line ending in '\n'.
std::string renderStatusTable(const std::vector<CommandStatus>& rows);

/// "exit 0", "SIGKILL", or "-" for a command that has not finished a run.
std::string lastExitText(const CommandStatus& s);

/// One JSON object: {"config", "script", "exit_code", "elapsed_s", "commands": [{name, group,
/// state, starts, restarts, exit_code, term_signal, sigkilled, cpu_total_s, cpu_mean_percent,
/// max_rss_mb, run_time_s, last_error}]}. cpu_mean_percent = cpu_total_s / run_time_s * 100.
std::string summaryJson(const std::vector<CommandStatus>& rows, const std::string& config,
                        const std::string& script, int exit_code, double elapsed_s);

/// Writes event lines and a status table to a stream. On a terminal the table is redrawn in place
/// (ANSI cursor-up + clear-to-end) and events scroll above it; otherwise the table is printed as
/// plain text blocks, each headed by a time stamp line.
class StatusDisplay {
 public:
  StatusDisplay(std::ostream& out, bool ansi) : out_(out), ansi_(ansi) {}
  void event(const std::string& line);
  void table(const std::string& header, const std::string& body);
  /// Leaves the last table on screen and stops redrawing over it.
  void release() {
    drawn_lines_ = 0;
    last_.clear();
  }

 private:
  void erase();
  std::ostream& out_;
  bool ansi_;
  int drawn_lines_ = 0;
  std::string last_;
};

}  // namespace pcvpc::procman
