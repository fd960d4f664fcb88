// ScriptRunner: actions run in order, waits hold the script until the condition holds (driven by
// files the test creates, not by clocks), impossible waits fail.
#include <gtest/gtest.h>

#include "pcvpc/procman/script_runner.hpp"
#include "test_util.hpp"

namespace pcvpc::procman {
namespace {

using testing::fileExists;
using testing::TempDir;

struct ScriptRun {
  TempDir dir;
  std::vector<std::string> events;
  std::unique_ptr<ProcessManager> manager;
  std::unique_ptr<ScriptRunner> runner;

  ScriptRun(const std::string& pmd, const std::string& script) {
    ManagerOptions o;
    o.log_dir = dir / "logs";
    o.on_event = [this](const std::string& e) { events.push_back(e); };
    manager = std::make_unique<ProcessManager>(parseConfig(pmd, "test.pmd"), o);
    runner = std::make_unique<ScriptRunner>(*manager, script);
  }
  ScriptRunner::Result step() {
    manager->poll();
    return runner->step();
  }
  ScriptRunner::Result finish() {
    testing::pollUntil([&] { step(); },
                       [&] { return runner->result() != ScriptRunner::Result::kRunning; });
    return runner->result();
  }
  int eventIndex(const std::string& part) const {
    for (std::size_t i = 0; i < events.size(); ++i) {
      if (events[i].find(part) != std::string::npos) return static_cast<int>(i);
    }
    return -1;
  }
};

TEST(ProcmanScript, WaitCmdStatusStoppedHoldsTheScriptUntilTheCommandExits) {
  TempDir gate_dir;
  const std::string release = gate_dir / "release";
  const std::string pmd = "cmd \"gate\" { exec = \"sh -c 'while [ ! -e " + release +
                          " ]; do sleep 0.02; done'\"; }\n"
                          "cmd \"after\" { exec = \"sleep 30\"; stop_signal = 15; }\n"
                          "script \"s\" {\n"
                          "  start cmd \"gate\";\n"
                          "  wait cmd \"gate\" status \"stopped\";\n"
                          "  start cmd \"after\" wait \"running\";\n"
                          "}\n";
  ScriptRun r(pmd, "s");
  for (int i = 0; i < 20; ++i) {
    ASSERT_EQ(r.step(), ScriptRunner::Result::kRunning);
    ::usleep(5000);
  }
  EXPECT_EQ(r.manager->state(0), ProcState::kRunning);
  EXPECT_EQ(r.manager->generation(1), 0) << "started before the wait was satisfied";
  EXPECT_EQ(r.runner->current(), "script \"s\": wait cmd \"gate\" status \"stopped\"");

  testing::writeFile(release, "");
  ASSERT_EQ(r.finish(), ScriptRunner::Result::kDone) << r.runner->error();
  EXPECT_EQ(r.manager->state(0), ProcState::kExited);
  EXPECT_EQ(r.manager->state(1), ProcState::kRunning);
  EXPECT_LT(r.eventIndex("gate: pid"), r.eventIndex("after: started"));
}

TEST(ProcmanScript, StartWaitStoppedRunsACommandToCompletion) {
  TempDir d;
  const std::string marker = d / "done";
  const std::string pmd = "cmd \"once\" { exec = \"sh -c 'sleep 0.1; touch " + marker +
                          "'\"; }\n"
                          "cmd \"quick\" { exec = \"true\"; }\n"
                          "script \"s\" {\n"
                          "  start cmd \"once\" wait \"stopped\";\n"
                          "  start cmd \"quick\" wait \"running\";\n"
                          "}\n";
  ScriptRun r(pmd, "s");
  ASSERT_EQ(r.finish(), ScriptRunner::Result::kDone) << r.runner->error();
  EXPECT_TRUE(fileExists(marker));
  EXPECT_EQ(r.manager->state(0), ProcState::kExited);
  EXPECT_EQ(r.manager->generation(1), 1);  // ran, even if it was already gone when checked
  EXPECT_EQ(r.runner->current(), "");
}

TEST(ProcmanScript, StartWaitRunningFailsWhenTheCommandCannotStart) {
  const std::string pmd =
      "cmd \"missing\" { exec = \"/nonexistent/bin/node\"; }\n"
      "cmd \"never\" { exec = \"sleep 30\"; }\n"
      "script \"s\" {\n"
      "  start cmd \"missing\" wait \"running\";\n"
      "  start cmd \"never\";\n"
      "}\n";
  ScriptRun r(pmd, "s");
  ASSERT_EQ(r.finish(), ScriptRunner::Result::kFailed);
  EXPECT_NE(r.runner->error().find("start cmd \"missing\" wait \"running\" (line 4)"),
            std::string::npos)
      << r.runner->error();
  EXPECT_NE(r.runner->error().find("/nonexistent/bin/node"), std::string::npos);
  EXPECT_EQ(r.manager->generation(1), 0);  // the script stopped at the failed step
}

TEST(ProcmanScript, WaitingForAnExitedCommandToRunFails) {
  const std::string pmd =
      "cmd \"once\" { exec = \"sh -c 'exit 0'\"; }\n"
      "script \"s\" {\n"
      "  start cmd \"once\" wait \"stopped\";\n"
      "  wait cmd \"once\" status \"running\";\n"
      "}\n";
  ScriptRun r(pmd, "s");
  ASSERT_EQ(r.finish(), ScriptRunner::Result::kFailed);
  EXPECT_NE(r.runner->error().find("will not run"), std::string::npos) << r.runner->error();
}

TEST(ProcmanScript, RunScriptGroupsAndEverythingCompose) {
  const std::string pmd =
      "group \"g\" {\n"
      "  cmd \"a\" { exec = \"sleep 30\"; stop_signal = 15; }\n"
      "  group \"h\" { cmd \"b\" { exec = \"sleep 30\"; stop_signal = 15; } }\n"
      "}\n"
      "cmd \"c\" { exec = \"sleep 30\"; stop_signal = 15; }\n"
      "script \"up\" {\n"
      "  start group \"g\" wait \"running\";\n"
      "  restart cmd \"a\" wait \"running\";\n"
      "  wait group \"g/h\" status \"running\";\n"
      "}\n"
      "script \"main\" {\n"
      "  run_script \"up\";\n"
      "  wait ms 10;\n"
      "  stop everything wait \"stopped\";\n"
      "}\n";
  ScriptRun r(pmd, "main");
  ASSERT_EQ(r.finish(), ScriptRunner::Result::kDone) << r.runner->error();
  EXPECT_EQ(r.manager->generation(0), 2);  // started, then restarted
  EXPECT_EQ(r.manager->generation(1), 1);
  EXPECT_EQ(r.manager->generation(2), 0);  // "c" is not in group "g"
  EXPECT_TRUE(r.manager->allStopped());
  const int up = r.eventIndex("script \"up\": start group \"g\" wait \"running\"");
  const int stop = r.eventIndex("script \"main\": stop everything wait \"stopped\"");
  ASSERT_GE(up, 0);
  EXPECT_GT(stop, up);
  EXPECT_GE(r.eventIndex("script completed"), stop);
}

TEST(ProcmanScript, UnknownScriptNameIsRejected) {
  TempDir d;
  ManagerOptions o;
  o.log_dir = d / "logs";
  ProcessManager m(parseConfig("script \"a\" { }\n"), o);
  EXPECT_THROW(ScriptRunner(m, "b"), std::invalid_argument);
  ScriptRunner empty(m, "a");
  EXPECT_EQ(empty.step(), ScriptRunner::Result::kDone);
}

}  // namespace
}  // namespace pcvpc::procman
