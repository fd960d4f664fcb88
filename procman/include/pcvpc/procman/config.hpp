#pragma once
/// @file
/// The procman config format (`.pmd`), as read by libbot's `procman-sheriff`, and its parser.
///
/// Grammar (compatible with libbot/procman's `sheriff_config.py`; `#` starts a comment that runs to
/// the end of the line; strings are double-quoted with `\n \t \r \\ \"` escapes, any other `\c`
/// stands for `c`; integers are unsigned decimal):
///
///     file    := { cmd | group | script }
///     cmd     := "cmd" STRING "{" { ATTR "=" (STRING | INTEGER) ";" } "}"
///     group   := "group" STRING "{" { cmd | group } "}"
///     script  := "script" STRING "{" { action } "}"
///     action  := ("start" | "stop" | "restart") target [ "wait" ("running" | "stopped") ] ";"
///              | "wait" "ms" INTEGER ";"
///              | "wait" ("cmd" | "group") STRING "status" ("running" | "stopped") ";"
///              | "run_script" STRING ";"
///     target  := "cmd" STRING | "group" STRING | "everything"
///
/// Command attributes: `exec` (string, required), `host` / `deputy` (string; a launcher started
/// with `--host NAME` runs only the commands of host NAME, else everything locally), `auto_respawn`
/// ("true" | "false", default false), `stop_signal` (integer 1..64, default 2 = SIGINT),
/// `stop_time_allowed` (integer seconds >= 1, default 7). Unknown attributes, wrong value types,
/// duplicate names, `/` in names, script references to unknown commands / groups / scripts and
/// `run_script` cycles are errors. Nested groups are named by their path, e.g. `"drivers/cameras"`;
/// repeating a group name at one level merges the blocks.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace pcvpc::procman {

/// A position in a config file; line and column are 1-based, a tab counts as one column.
struct SourceLocation {
  int line = 0;
  int column = 0;
};

/// One `cmd` block.
struct CommandSpec {
  std::string name;   ///< command id (unique in the file)
  std::string group;  ///< enclosing group path ("" at top level, "a/b" when nested)
  std::string exec;   ///< command line: `VAR=val` prefixes, `${VAR}`, shell-like quoting
  std::string host = "localhost";
  bool auto_respawn = false;
  int stop_signal = 2;          ///< signal sent to the process group on stop
  int stop_time_allowed_s = 7;  ///< [s] before the group gets SIGKILL
  SourceLocation where;
};

enum class TargetKind { kCmd, kGroup, kEverything };
enum class WaitFor { kNone, kRunning, kStopped };

/// One script action.
struct ScriptAction {
  enum class Type { kStart, kStop, kRestart, kWaitMs, kWaitStatus, kRunScript };
  Type type = Type::kStart;
  TargetKind target = TargetKind::kEverything;  ///< start/stop/restart/wait status
  std::string name;               ///< cmd id, group path or script name ("" for everything)
  WaitFor wait = WaitFor::kNone;  ///< start/stop/restart: optional; wait status: required
  int64_t ms = 0;                 ///< wait ms: [ms]
  SourceLocation where;           ///< of the action keyword
  SourceLocation name_where;      ///< of the target / script name string

  /// The action as it would be written in the file, e.g. `start group "sim" wait "running"`.
  std::string describe() const;
};

struct Script {
  std::string name;
  std::vector<ScriptAction> actions;
  SourceLocation where;
};

/// A parsed, cross-checked config file.
struct Config {
  std::string file;                   ///< name used in messages
  std::vector<CommandSpec> commands;  ///< in file order
  std::vector<std::string> groups;    ///< every group path, in file order of first appearance
  std::vector<Script> scripts;

  /// Index into `commands`, or -1.
  int findCommand(const std::string& name) const;
  bool hasGroup(const std::string& path) const;
  const Script* findScript(const std::string& name) const;
  /// Indices of the commands a target covers (a group includes its subgroups), in file order.
  std::vector<std::size_t> commandsIn(TargetKind kind, const std::string& name) const;
  /// The part of the config one host's launcher runs (`pcvpc_procman --host NAME`): the commands
  /// whose `host` / `deputy` is `host`, every group, and the scripts without the actions on
  /// commands of other hosts (start / stop / restart / wait on a `cmd` this launcher does not
  /// run: it cannot see them). Group and `everything` actions then cover the local commands.
  Config forHost(const std::string& host) const;
  /// Every host named by a command, in file order of first appearance.
  std::vector<std::string> hosts() const;
};

/// A syntax or consistency error; `what()` is `file:line:col: error: message`.
class ParseError : public std::runtime_error {
 public:
  ParseError(std::string file, SourceLocation where, std::string message, std::string source_line);
  const std::string& file() const { return file_; }
  int line() const { return where_.line; }
  int column() const { return where_.column; }
  const std::string& message() const { return message_; }
  /// `what()` followed by the offending source line and a caret under the column.
  std::string withContext() const;

 private:
  std::string file_;
  SourceLocation where_;
  std::string message_;
  std::string source_line_;
};

/// Parses config text. @param file_name used in error messages only. @throws ParseError
Config parseConfig(const std::string& text, const std::string& file_name = "<string>");

/// Reads and parses a file. @throws ParseError (also when the file cannot be read, at 0:0)
Config loadConfig(const std::string& path);

}  // namespace pcvpc::procman
