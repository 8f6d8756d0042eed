// Tests for src/util/cores.cpp: the count follows the thread's CPU affinity
// (what taskset sets), so a process pinned to one core has none to spare.
#include "robodance/util/cores.hpp"

#include <gtest/gtest.h>
#include <sched.h>

namespace robodance::util {
namespace {

TEST(UsableCores, FollowsTheAffinity) {
  cpu_set_t all;
  CPU_ZERO(&all);
  ASSERT_EQ(sched_getaffinity(0, sizeof all, &all), 0);
  const int n = CPU_COUNT(&all);
  EXPECT_EQ(usable_cores(), n);
  int first = 0;
  while (!CPU_ISSET(first, &all)) ++first;
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(first, &one);
  ASSERT_EQ(sched_setaffinity(0, sizeof one, &one), 0);
  const int pinned = usable_cores();
  ASSERT_EQ(sched_setaffinity(0, sizeof all, &all), 0);  // before any assertion can return
  EXPECT_EQ(pinned, 1);
  EXPECT_EQ(usable_cores(), n);
}

}  // namespace
}  // namespace robodance::util
