#!/usr/bin/env bash
# Builds robodance and runs the whole test suite with ctest (2 jobs).
#   scripts/test.sh           release build (build/release)
#   scripts/test.sh asan      AddressSanitizer + UndefinedBehaviorSanitizer build (build/asan)
#   scripts/test.sh tsan      ThreadSanitizer build (build/tsan, clang-14): the tests
#                             of the threaded code only; any report fails the run
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"
SETUP_NO_BUILD=1 bash scripts/setup.sh
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset"
if [ "$preset" = tsan ]; then
  # What runs more than one thread: the live audio path (the capture ring,
  # pipes, a file played at speed, JACK, playback), the live dancer and its
  # thread, the live commands, the learner's path prefetch and PathMemo,
  # the block trackers run in threads of their own (the committee).
  # The rest of the suite is single-threaded.
  # (cli.Cli.ALiveSessionLogRendersToAVideo is left out: its live part is the
  # others', and its video is Mesa's threads, uninstrumented.)
  threaded='^(audio\.(PushSource|Pipe|PipeWav|FileAtSpeed|Device|JackDevice|Playback)\.'
  threaded+='|dance\.(LiveDance|LiveSession)\.|cli\.Cli\.Live|cli\.LiveJack\.'
  threaded+='|learn\.Learn\.|robot\.PathMemo\.|beat\.(BlockTracker|Committee)\.)'
  ctest --preset tsan -R "$threaded"
  # The ROS backend, the simulated robot's servo thread and their callbacks,
  # serially and in real time as below. A test that fails is run once more
  # (a missed deadline on a loaded machine), but a race reported in any
  # attempt fails the run: the log is searched for it.
  log="build/tsan/ros_tests.log"
  status=0
  ctest --preset tsan -R '^robot_ros\.' --repeat until-pass:2 --output-log "$log" || status=$?
  if grep -q 'WARNING: ThreadSanitizer' "$log"; then
    echo "test.sh: ThreadSanitizer reported in the ROS tests (see $log)" >&2
    exit 1
  fi
  exit "$status"
fi
# Everything but the ROS integration tests, in parallel.
ctest --preset "$preset" -E '^robot_ros\.'
# The ROS tests drive a simulated robot in real time against 20 ms beat
# deadlines (one at a time, RUN_SERIAL): a test that misses one because the
# machine stalled is run again, up to twice more, and must then pass.
ctest --preset "$preset" -R '^robot_ros\.' --repeat until-pass:3
# After the release tests: a short run of every fuzz harness (fuzz/, ctest
# fuzz.NAME, a fixed seed and number of inputs each, two at a time) when
# clang-14 is there.
if [ "$preset" = release ] && command -v clang++-14 >/dev/null; then
  cmake --preset fuzz >/dev/null
  cmake --build --preset fuzz
  ctest --preset fuzz -j 2
fi
