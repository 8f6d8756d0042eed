#!/usr/bin/env bash
# Builds robodance and runs the whole test suite with ctest (2 jobs).
#   scripts/test.sh           release build (build/release)
#   scripts/test.sh asan      AddressSanitizer + UndefinedBehaviorSanitizer build (build/asan)
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"
SETUP_NO_BUILD=1 bash scripts/setup.sh
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset"
# Everything but the ROS integration tests, in parallel.
ctest --preset "$preset" -E '^robot_ros\.'
# The ROS tests drive a simulated robot in real time against 20 ms beat
# deadlines (one at a time, RUN_SERIAL): a test that misses one because the
# machine stalled is run again, up to twice more, and must then pass.
ctest --preset "$preset" -R '^robot_ros\.' --repeat until-pass:3
# After the release tests: a short run of every fuzz harness (fuzz/, ctest
# fuzz.NAME, about 20 s each, two at a time) when clang-14 is there.
if [ "$preset" = release ] && command -v clang++-14 >/dev/null; then
  cmake --preset fuzz >/dev/null
  cmake --build --preset fuzz
  ctest --preset fuzz -j 2
fi
