// setRealtimePriority: out-of-range priorities are errors, 0 changes nothing, and it gets
// SCHED_FIFO exactly when the system allows it (oracle: sched_setscheduler called directly),
// reporting the policy it ends up with truthfully. Child processes keep the test binary on normal
// scheduling.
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

// Runs fn in a child process and returns its exit code.
template <typename Fn>
int inChild(Fn fn) {
  const pid_t pid = fork();
  if (pid == 0) _exit(fn());
  int status = 0;
  if (pid < 0 || waitpid(pid, &status, 0) != pid || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

TEST(RealtimePriority, GetsSchedFifoExactlyWhenTheSystemAllowsIt) {
  // Oracle: may this process use SCHED_FIFO at all? (asked with the system call directly)
  const int allowed = inChild([] {
    sched_param sp{};
    sp.sched_priority = 7;
    return sched_setscheduler(0, SCHED_FIFO, &sp) == 0 ? 1 : 0;
  });
  ASSERT_TRUE(allowed == 0 || allowed == 1);
  // 10: reported real time and got SCHED_FIFO 7; 11: reported normal and kept it; 1: disagree.
  const int got = inChild([] {
    const bool rt = setRealtimePriority(7, "test child");
    sched_param sp{};
    sched_getparam(0, &sp);
    const bool fifo = sched_getscheduler(0) == SCHED_FIFO && sp.sched_priority == 7;
    return rt == fifo ? (rt ? 10 : 11) : 1;
  });
  EXPECT_EQ(got, allowed ? 10 : 11) << "setRealtimePriority disagrees with what the system allows";
  if (!allowed) std::cout << "SCHED_FIFO not permitted here: checked the fallback path\n";
}

}  // namespace
}  // namespace pcvpc::transport
