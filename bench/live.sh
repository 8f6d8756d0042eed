#!/usr/bin/env bash
# The live session's figures (bench/live_bench.cpp): causal beat F-measure of
# the live beats against the offline paper method and aubio, the time to lock
# again after a tempo change (stepchange and accel tracks; target: median
# < 3 s), how far ahead beats and moves are known, the cost of learning a
# tempo band, and CPU at real speed (target: < 10 % of one core).
#   bench/live.sh [BUILD_DIR] [CORPUS_DIR]    (default build/release, ../shared/corpus/synth)
# Without the corpus, the bench synthesises its own steady, step and ramp tracks.
# The real-speed run takes as long as its track (30 s); LIVE_REALTIME=0 skips it.
# It measures the live learned tracker, as `robodance live` runs it; LIVE_METHOD=paper
# measures the paper's two-state tracker (`live --method paper`).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-build/release}
corpus=${2:-$here/../../shared/corpus/synth}
bench="$build/bench/robodance_bench_live"
[[ -x $bench ]] || { echo "live: $bench not built (cmake --build $build --target robodance_bench_live)" >&2; exit 1; }

args=()
case ${LIVE_METHOD:-learned} in
  learned) args+=(--learned) ;;
  paper) ;;
  *) echo "live: LIVE_METHOD must be learned or paper, got '$LIVE_METHOD'" >&2; exit 2 ;;
esac
command -v aubio >/dev/null && args+=(--aubio) || echo "live: aubio not installed: no aubio column" >&2
files=()
if [[ -d $corpus ]]; then
  # Every style once (the first track of each) plus every tempo-change track.
  for f in "$corpus"/*-00.flac "$corpus"/stepchange-0[12].flac "$corpus"/accel-0[12].flac; do
    [[ -e $f && -e ${f%.*}.beats ]] && files+=("$f")
  done
  echo "corpus: $corpus (${#files[@]} tracks)"
else
  echo "corpus: $corpus absent; synthesised tracks"
fi
if [[ ${LIVE_REALTIME:-1} != 0 ]]; then
  rt=synth  # the bench synthesises a 30 s tempo-step track
  [[ -e $corpus/stepchange-00.flac ]] && rt=$corpus/stepchange-00.flac
  args+=(--realtime "$rt")
fi
args+=(--precompute)
"$bench" "${args[@]}" "${files[@]}"
