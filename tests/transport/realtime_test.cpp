// setRealtimePriority: out-of-range priorities are errors, 0 changes nothing, and the return value
// tells the truth about the scheduling policy the process ends up with (checked in a child
// process with sched_getscheduler, so the test binary itself keeps normal scheduling).
#include <gtest/gtest.h>
#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <iostream>
#include <stdexcept>

#include "pcvpc/transport/lcm_binding.hpp"

namespace pcvpc::transport {
namespace {

TEST(RealtimePriority, RejectsOutOfRangeAndLeavesSchedulingAloneAtZero) {
  EXPECT_THROW(setRealtimePriority(100, "test"), std::invalid_argument);
  EXPECT_THROW(setRealtimePriority(-1, "test"), std::invalid_argument);
  const int before = sched_getscheduler(0);
  EXPECT_FALSE(setRealtimePriority(0, "test"));
  EXPECT_EQ(sched_getscheduler(0), before);
}

TEST(RealtimePriority, ReturnValueMatchesThePolicyTheProcessGets) {
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const bool rt = setRealtimePriority(7, "test child");
    sched_param sp{};
    sched_getparam(0, &sp);
    const bool fifo = sched_getscheduler(0) == SCHED_FIFO && sp.sched_priority == 7;
    _exit(rt == fifo ? (rt ? 10 : 11) : 1);
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  const int code = WEXITSTATUS(status);
  EXPECT_TRUE(code == 10 || code == 11) << "setRealtimePriority's result disagrees with the policy";
  if (code == 11) std::cout << "SCHED_FIFO not permitted here: checked the fallback path\n";
}

}  // namespace
}  // namespace pcvpc::transport
