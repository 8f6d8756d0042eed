/// \file cores.hpp
/// How many cores this process may run on: the cores of its CPU affinity
/// (taskset, a container's cpuset), not the machine's. Under `taskset -c 0`
/// it is 1 however many the machine has. A CPU quota (cgroup cpu.max) is
/// not seen: it limits time, not which cores.
#pragma once

namespace robodance::util {

/// At least 1.
int usable_cores();

}  // namespace robodance::util
