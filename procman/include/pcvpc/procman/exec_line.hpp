#pragma once
/// @file
/// Turning a command's `exec` string into an environment and an argv, without a shell.
///
/// Rules (a small, predictable subset of POSIX shell word splitting):
/// - Words are separated by unquoted blanks. `'...'` is literal; inside `"..."` only `\"`, `\\`,
///   `\$` are escapes and variables expand; outside quotes `\c` stands for `c`.
/// - `${NAME}` and `$NAME` expand from the *launcher's* environment (the lookup function), both in
///   and out of double quotes, never inside single quotes. An expanded value is never re-split
///   (as if it were written `"${NAME}"`). A `$` not followed by a name is literal.
/// - An undefined variable is an error (ExecError naming it): a flight stack started with a
///   missing `${PCVPC_BIN}` should fail loudly at launch, not run `/pcvpc_sim`.
///   `${NAME:-text}` gives `text` (itself expanded; only `\c` escapes) when NAME is unset or
///   empty, as in sh. Meant for fallbacks between variables, not for parameter values.
/// - Leading words of the form `NAME=value` (NAME unquoted, `[A-Za-z_][A-Za-z0-9_]*`) are set in
///   the child's environment; the first other word is the program, looked up in the child's PATH.

#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace pcvpc::procman {

/// Looks a variable up; std::nullopt when undefined.
using EnvLookup = std::function<std::optional<std::string>(const std::string&)>;

/// getenv() of the calling process.
std::optional<std::string> processEnv(const std::string& name);

class ExecError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ExecLine {
  std::vector<std::pair<std::string, std::string>> env;  ///< prefix assignments, in order
  std::vector<std::string> argv;                         ///< argv[0] is the program as written
};

/// @throws ExecError on an undefined variable, an unterminated quote or a missing program.
ExecLine parseExecLine(const std::string& exec, const EnvLookup& lookup = processEnv);

/// The child's environment: `base` (as `NAME=value` strings) with `line.env` applied on top.
std::vector<std::string> childEnvironment(const std::vector<std::string>& base,
                                          const ExecLine& line);

/// Resolves `program` like execvp() would with the given PATH value: a name containing '/' is
/// used as it is (relative to the working directory); otherwise the first executable regular file
/// in PATH. @throws ExecError when the program does not exist or is not executable.
std::string resolveProgram(const std::string& program, const std::string& path_value);

}  // namespace pcvpc::procman
