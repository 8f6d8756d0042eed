#include "robodance/util/cores.hpp"

#include <sched.h>

#include <algorithm>
#include <thread>

namespace robodance::util {

int usable_cores() {
  int cores = int(std::thread::hardware_concurrency());
#ifdef __linux__
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) cores = CPU_COUNT(&set);
#endif
  return std::max(1, cores);
}

}  // namespace robodance::util
