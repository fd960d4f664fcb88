#include "pcvpc/procman/status_table.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

namespace pcvpc::procman {

namespace {

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), f, v);
  return buf;
}

std::string jsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof(buf), "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string jsonNumber(double v) { return std::isfinite(v) ? fmt("%.3f", v) : "null"; }

}  // namespace

std::string lastExitText(const CommandStatus& s) {
  if (s.term_signal != 0) {
    const char* abbrev = sigabbrev_np(s.term_signal);
    return abbrev != nullptr ? std::string("SIG") + abbrev : "sig " + std::to_string(s.term_signal);
  }
  if (s.exit_code >= 0) return "exit " + std::to_string(s.exit_code);
  return "-";
}

std::string renderStatusTable(const std::vector<CommandStatus>& rows) {
  std::vector<std::vector<std::string>> cells;
  cells.push_back(
      {"NAME", "GROUP", "PID", "STATE", "RESTARTS", "CPU%", "RSS_MB", "UPTIME_S", "LAST_EXIT"});
  for (const auto& r : rows) {
    const bool live = r.pid != 0;
    cells.push_back({r.name, r.group.empty() ? "-" : r.group, live ? std::to_string(r.pid) : "-",
                     stateName(r.state), std::to_string(r.restarts),
                     live ? fmt("%.1f", r.cpu_percent) : "-", live ? fmt("%.1f", r.rss_mb) : "-",
                     live ? fmt("%.1f", r.uptime_s) : "-", lastExitText(r)});
  }
  std::vector<std::size_t> width(cells[0].size(), 0);
  for (const auto& row : cells) {
    for (std::size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  }
  std::string out;
  for (const auto& row : cells) {
    std::string line;
    for (std::size_t c = 0; c < row.size(); ++c) {
      // Text columns left-aligned, numbers right-aligned.
      const bool right = c == 2 || (c >= 4 && c <= 7);
      const std::string pad(width[c] - row[c].size(), ' ');
      line += right ? pad + row[c] : row[c] + pad;
      if (c + 1 < row.size()) line += "  ";
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    out += line + "\n";
  }
  return out;
}

std::string summaryJson(const std::vector<CommandStatus>& rows, const std::string& config,
                        const std::string& script, int exit_code, double elapsed_s) {
  std::ostringstream o;
  o << "{\"config\": " << jsonString(config) << ", \"script\": " << jsonString(script)
    << ", \"exit_code\": " << exit_code << ", \"elapsed_s\": " << jsonNumber(elapsed_s)
    << ", \"commands\": [";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const CommandStatus& r = rows[i];
    const double mean = r.run_time_s > 0.0 ? 100.0 * r.cpu_total_s / r.run_time_s : 0.0;
    o << (i ? ", " : "") << "{\"name\": " << jsonString(r.name)
      << ", \"group\": " << jsonString(r.group) << ", \"state\": " << jsonString(stateName(r.state))
      << ", \"starts\": " << r.starts << ", \"restarts\": " << r.restarts
      << ", \"exit_code\": " << r.exit_code << ", \"term_signal\": " << r.term_signal
      << ", \"sigkilled\": " << (r.sigkilled ? "true" : "false")
      << ", \"cpu_total_s\": " << jsonNumber(r.cpu_total_s)
      << ", \"cpu_mean_percent\": " << jsonNumber(mean)
      << ", \"max_rss_mb\": " << jsonNumber(r.max_rss_mb)
      << ", \"run_time_s\": " << jsonNumber(r.run_time_s)
      << ", \"last_error\": " << jsonString(r.last_error) << "}";
  }
  o << "]}\n";
  return o.str();
}

void StatusDisplay::erase() {
  if (ansi_ && drawn_lines_ > 0) {
    out_ << "\x1b[" << drawn_lines_ << "F\x1b[J";  // to the table's first line, clear below
    drawn_lines_ = 0;
  }
}

void StatusDisplay::event(const std::string& line) {
  erase();
  out_ << line << "\n";
  if (ansi_ && !last_.empty()) {
    out_ << last_;
    drawn_lines_ = static_cast<int>(std::count(last_.begin(), last_.end(), '\n'));
  }
  out_.flush();
}

void StatusDisplay::table(const std::string& header, const std::string& body) {
  erase();
  last_ = header + "\n" + body;
  out_ << last_;
  if (ansi_) drawn_lines_ = static_cast<int>(std::count(last_.begin(), last_.end(), '\n'));
  out_.flush();
}

}  // namespace pcvpc::procman
