#!/usr/bin/env bash
# Runs one libFuzzer harness for a while on a scratch copy of its seeds and
# regressions, so the checkout is never modified.
#   fuzz/run.sh FUZZER NAME SECONDS OUTDIR [RUNS]
# With RUNS the run is libFuzzer's -seed=1 -runs=RUNS (SECONDS only a cap):
# the same inputs on every machine, so what passed here passes in CI, and a
# finding there comes back here. Without it, a new random walk each time
# (bench/fuzz.sh: the long runs that look for new findings).
# fuzz/dict/NAME.dict, when there, is the run's dictionary. OUTDIR gets
# corpus/ (the scratch corpus, grown by the run), artifacts/ (a crash-,
# leak-, timeout- or oom- file per finding) and log. Exit status: libFuzzer's
# (non-zero on a finding).
set -euo pipefail
fuzzer="$(realpath "$1")" name="$2" seconds="$3" out="$(realpath -m "$4")" runs="${5:-}"
src="$(cd "$(dirname "$0")" && pwd)"
rm -rf "$out"
mkdir -p "$out/corpus" "$out/artifacts"
for d in "$src/corpus/$name" "$src/regressions/$name"; do
  if [ -d "$d" ]; then find "$d" -maxdepth 1 -type f ! -name '.*' -exec cp {} "$out/corpus/" \;; fi
done
ls "$out/corpus" | wc -l >"$out/seeds"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:allocator_may_return_null=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$src/../cmake/lsan.supp}"
cd "$out"  # the URDF harness resolves relative mesh paths from here
dict=()
if [ -e "$src/dict/$name.dict" ]; then dict=(-dict="$src/dict/$name.dict"); fi
fixed=()
if [ -n "$runs" ]; then fixed=(-seed=1 -runs="$runs"); fi
status=0
"$fuzzer" "${dict[@]}" "${fixed[@]}" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=1 -print_final_stats=1 \
  -artifact_prefix="$out/artifacts/" "$out/corpus" >"$out/log" 2>&1 || status=$?
# A timeout that does not come back when its input runs alone was the
# machine stalling the run (seen once, in fs::status, on a loaded 2-core box),
# not the parser: it moves to stalls/ and is not a finding.
if [ "$status" -ne 0 ]; then
  for t in "$out"/artifacts/timeout-*; do
    [ -e "$t" ] || continue
    if "$fuzzer" -timeout=1 -runs=3 "$t" >>"$out/recheck.log" 2>&1; then
      mkdir -p "$out/stalls"
      mv "$t" "$out/stalls/"
    fi
  done
  if [ -z "$(ls "$out/artifacts")" ]; then
    echo "fuzz $name: a timeout that did not recur alone (a stalled machine), kept in $out/stalls" >&2
    status=0
  fi
fi
if [ "$status" -ne 0 ]; then
  echo "fuzz $name: finding (exit $status): $(ls "$out/artifacts")" >&2
  tail -n 40 "$out/log" >&2
fi
exit "$status"
