#!/usr/bin/env bash
# Fuzzes every harness (fuzz/) for a while, one at a time, and prints a table:
# executions, executions per second, coverage (libFuzzer's cov/ft counters),
# corpus size before -> after, and findings (crash-, leak-, timeout- and oom-
# files, kept under build/fuzz/bench-runs/NAME/artifacts; a timeout that does
# not recur when its input runs alone is a stalled machine, see fuzz/run.sh).
# Each run works on a scratch copy of fuzz/corpus/NAME + fuzz/regressions/NAME
# (fuzz/run.sh: -rss_limit_mb=2048 -timeout=1), so the checkout is not modified;
# a new corpus worth keeping is in build/fuzz/bench-runs/NAME/corpus.
#   bench/fuzz.sh [SECONDS_PER_HARNESS]     (default 60)
#   HARNESSES="poses urdf" bench/fuzz.sh 600    (only those)
# Exits non-zero when any harness had a finding.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
command -v clang++-14 >/dev/null || { echo "fuzz: clang++-14 is missing (apt-get install clang-14 libclang-rt-14-dev)" >&2; exit 1; }
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz
read -r -a names <<<"${HARNESSES:-$(cd fuzz/corpus && ls -d */ | tr -d / | tr '\n' ' ')}"
runs=build/fuzz/bench-runs
mkdir -p "$runs"
stat_of() { sed -n "s/^stat::$1: *//p" "$2" 2>/dev/null | tail -n 1; }
rows=()
failed=0
for n in "${names[@]}"; do
  echo "fuzz: $n for $seconds s" >&2
  status=0
  nice -n 10 bash fuzz/run.sh "build/fuzz/fuzz/fuzz_$n" "$n" "$seconds" "$runs/$n" 2>/dev/null || status=$?
  log="$runs/$n/log"
  execs=$(stat_of number_of_executed_units "$log")
  rate=$(stat_of average_exec_per_sec "$log")
  cov=$(grep -oE 'cov: [0-9]+ ft: [0-9]+' "$log" 2>/dev/null | tail -n 1 | awk '{print $2 "/" $4}' || true)
  corpus="$(cat "$runs/$n/seeds") -> $(ls "$runs/$n/corpus" | wc -l)"
  findings=$(ls "$runs/$n/artifacts" | tr '\n' ' ')
  stalls=$(find "$runs/$n" -path "*/stalls/*" -type f 2>/dev/null | wc -l)
  if [ "$status" -ne 0 ] || [ -n "$findings" ]; then
    failed=1
    findings="${findings:-exit $status (see $log)}"
  fi
  if [ "$stalls" -gt 0 ]; then findings="${findings:-none} (run ended by a timeout that did not recur alone)"; fi
  rows+=("$(printf '%-14s %12s %9s %13s %14s  %s' "$n" "${execs:--}" "${rate:--}" "${cov:--}" "$corpus" "${findings:-none}")")
done
printf '%-14s %12s %9s %13s %14s  %s\n' harness executions exec/s cov/features corpus findings
printf '%s\n' "${rows[@]}"
exit "$failed"
