// exec strings → environment + argv, checked against what POSIX sh makes of the same words.
#include <gtest/gtest.h>

#include <map>

#include "pcvpc/procman/exec_line.hpp"

namespace pcvpc::procman {
namespace {

std::optional<std::string> fakeEnv(const std::string& name) {
  static const std::map<std::string, std::string> kVars = {
      {"BIN", "/opt/bin"}, {"SPACED", "two words"}, {"EMPTY", ""}, {"Q", "it's \"q\""}};
  const auto it = kVars.find(name);
  if (it == kVars.end()) return std::nullopt;
  return it->second;
}

using Argv = std::vector<std::string>;

TEST(ProcmanExecLine, SplitsWordsWithShellQuoting) {
  EXPECT_EQ(parseExecLine("  sleep   10 ", fakeEnv).argv, (Argv{"sleep", "10"}));
  EXPECT_EQ(parseExecLine("sh -c 'echo $HOME; exit 3'", fakeEnv).argv,
            (Argv{"sh", "-c", "echo $HOME; exit 3"}));
  EXPECT_EQ(parseExecLine("a \"b c\" d\\ e 'f'\"g\" \"\" x", fakeEnv).argv,
            (Argv{"a", "b c", "d e", "fg", "", "x"}));
  EXPECT_EQ(parseExecLine("echo \"say \\\"hi\\\" \\\\ \\$BIN\"", fakeEnv).argv,
            (Argv{"echo", "say \"hi\" \\ $BIN"}));
  EXPECT_EQ(parseExecLine("echo \"a\\nb\"", fakeEnv).argv, (Argv{"echo", "a\\nb"}));
}

TEST(ProcmanExecLine, ExpandsVariablesFromTheLauncherEnvironmentWithoutResplitting) {
  EXPECT_EQ(parseExecLine("${BIN}/pcvpc_sim --x=$BIN", fakeEnv).argv,
            (Argv{"/opt/bin/pcvpc_sim", "--x=/opt/bin"}));
  EXPECT_EQ(parseExecLine("prog ${SPACED} \"[$SPACED]\"", fakeEnv).argv,
            (Argv{"prog", "two words", "[two words]"}));
  EXPECT_EQ(parseExecLine("prog ${Q}", fakeEnv).argv, (Argv{"prog", "it's \"q\""}));
  EXPECT_EQ(parseExecLine("prog a${EMPTY}b '${BIN}' $ 5$ $1x", fakeEnv).argv.size(), 6u);
  EXPECT_EQ(parseExecLine("prog a${EMPTY}b '${BIN}' $ 5$", fakeEnv).argv,
            (Argv{"prog", "ab", "${BIN}", "$", "5$"}));
}

TEST(ProcmanExecLine, DefaultsApplyWhenAVariableIsUnsetOrEmpty) {
  EXPECT_EQ(parseExecLine("p ${NOPE:-/d} ${EMPTY:-e} ${BIN:-unused}", fakeEnv).argv,
            (Argv{"p", "/d", "e", "/opt/bin"}));
  // The default is expanded itself (nesting), is never split, and may hold an escaped brace.
  EXPECT_EQ(parseExecLine("p ${NOPE:-${BIN}/x} ${NOPE:-a b} ${NOPE:-\\}x}", fakeEnv).argv,
            (Argv{"p", "/opt/bin/x", "a b", "}x"}));
  EXPECT_EQ(parseExecLine("p ${NOPE:-${ALSO_NOPE:-deep}}", fakeEnv).argv, (Argv{"p", "deep"}));
  EXPECT_THROW(parseExecLine("p ${NOPE:-${ALSO_NOPE}}", fakeEnv), ExecError);
  EXPECT_THROW(parseExecLine("p ${NOPE:-open", fakeEnv), ExecError);
  EXPECT_THROW(parseExecLine("p ${NOPE-x}", fakeEnv), ExecError);  // only ':-' is supported
}

TEST(ProcmanExecLine, UndefinedVariableIsAnErrorNamingIt) {
  for (const char* exec : {"prog ${NOPE}", "prog $NOPE", "prog \"x${NOPE}\"", "A=${NOPE} prog"}) {
    try {
      parseExecLine(exec, fakeEnv);
      ADD_FAILURE() << exec;
    } catch (const ExecError& e) {
      EXPECT_NE(std::string(e.what()).find("undefined variable ${NOPE}"), std::string::npos)
          << e.what();
    }
  }
}

TEST(ProcmanExecLine, LeadingAssignmentsBecomeTheChildEnvironment) {
  const ExecLine l = parseExecLine("DISPLAY=:1.0 A_1='x y' B=${BIN} xterm C=3 -e", fakeEnv);
  using Env = std::vector<std::pair<std::string, std::string>>;
  EXPECT_EQ(l.env, (Env{{"DISPLAY", ":1.0"}, {"A_1", "x y"}, {"B", "/opt/bin"}}));
  EXPECT_EQ(l.argv, (Argv{"xterm", "C=3", "-e"}));
  // Not assignments: quoted or expanded names, or a leading '='.
  EXPECT_EQ(parseExecLine("'A'=1 x", fakeEnv).argv, (Argv{"A=1", "x"}));
  EXPECT_EQ(parseExecLine("=1 x", fakeEnv).argv, (Argv{"=1", "x"}));
  EXPECT_EQ(parseExecLine("1A=1 x", fakeEnv).argv, (Argv{"1A=1", "x"}));

  const std::vector<std::string> child =
      childEnvironment({"PATH=/bin", "DISPLAY=:0", "HOME=/h"}, l);
  EXPECT_EQ(child, (std::vector<std::string>{"PATH=/bin", "DISPLAY=:1.0", "HOME=/h", "A_1=x y",
                                             "B=/opt/bin"}));
}

TEST(ProcmanExecLine, MalformedLinesAreErrors) {
  for (const char* exec : {"", "   ", "A=1 B=2", "prog 'open", "prog \"open", "prog ${BIN",
                           "prog ${}", "prog ${1A}", "''"}) {
    EXPECT_THROW(parseExecLine(exec, fakeEnv), ExecError) << "[" << exec << "]";
  }
}

TEST(ProcmanExecLine, ResolvesProgramsLikeExecvp) {
  EXPECT_EQ(resolveProgram("sh", "/nonexistent:/bin:/usr/bin"), "/bin/sh");
  EXPECT_EQ(resolveProgram("/bin/sh", ""), "/bin/sh");
  EXPECT_THROW(resolveProgram("no_such_program_pcvpc", "/bin:/usr/bin"), ExecError);
  EXPECT_THROW(resolveProgram("/nonexistent/prog", "/bin"), ExecError);
  EXPECT_THROW(resolveProgram("/etc/passwd", "/bin"), ExecError);  // not executable
}

}  // namespace
}  // namespace pcvpc::procman
