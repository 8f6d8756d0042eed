#!/usr/bin/env bash
# Beat-tracking accuracy and speed, one table:
#   - accuracy: ../shared/corpus/score.py (mir_eval) on the shared corpus for
#     `robodance beats --method committee`, `--method learned`, its causal `--realtime`,
#     `--method multifeature`, `--method paper` and `aubio beat`
#     (per-style tables from score.py first, then the summary);
#   - speed: wall and CPU time (best of 3) of each beat command on one 5-minute
#     44.1 kHz stereo WAV built with sox from the corpus, decode included;
#     the committee also on one core (row committee@1cpu, taskset -c 0).
#
# Usage: bench/beat_accuracy.sh [CORPUS_DIR]
# Environment (each command takes '{wav}' where the file goes):
#   ROBODANCE   the CLI (default: build/release/robodance)
#   COMMITTEE_BEATS COMMITTEE_TEMPO  committee commands (default: ... --method committee)
#   LEARNED_BEATS LEARNED_TEMPO  learned-method commands (default: ... --method learned)
#   CAUSAL_BEATS CAUSAL_TEMPO    its causal tracker (default: ... --method learned --realtime)
#   MF_BEATS    MF_TEMPO     multifeature commands (default: $ROBODANCE beats/tempo ... --method multifeature)
#   PAPER_BEATS PAPER_TEMPO  paper-method commands
#   AUBIO_BEATS AUBIO_TEMPO  aubio's (default: aubio beat {wav} / aubio tempo {wav})
#   SKIP        space-separated tracker names to leave out (committee learned causal multifeature paper aubio)
set -euo pipefail

here=$(cd "$(dirname "$0")/.." && pwd)
corpus=${1:-$here/../shared/corpus/synth}
score=$(dirname "$corpus")/score.py
python=/usr/bin/python3
ROBODANCE=${ROBODANCE:-$here/build/release/robodance}
COMMITTEE_BEATS=${COMMITTEE_BEATS:-"$ROBODANCE beats {wav} --method committee"}
COMMITTEE_TEMPO=${COMMITTEE_TEMPO:-"$ROBODANCE tempo {wav} --method committee"}
LEARNED_BEATS=${LEARNED_BEATS:-"$ROBODANCE beats {wav} --method learned"}
LEARNED_TEMPO=${LEARNED_TEMPO:-"$ROBODANCE tempo {wav} --method learned"}
CAUSAL_BEATS=${CAUSAL_BEATS:-"$ROBODANCE beats {wav} --method learned --realtime"}
CAUSAL_TEMPO=${CAUSAL_TEMPO:-"$ROBODANCE tempo {wav} --method learned --realtime"}
MF_BEATS=${MF_BEATS:-"$ROBODANCE beats {wav} --method multifeature"}
MF_TEMPO=${MF_TEMPO:-"$ROBODANCE tempo {wav} --method multifeature"}
PAPER_BEATS=${PAPER_BEATS:-"$ROBODANCE beats {wav} --method paper"}
PAPER_TEMPO=${PAPER_TEMPO:-"$ROBODANCE tempo {wav} --method paper"}
AUBIO_BEATS=${AUBIO_BEATS:-"aubio beat {wav}"}
AUBIO_TEMPO=${AUBIO_TEMPO:-"aubio tempo {wav}"}
SKIP=${SKIP:-}

[[ -f $score ]] || { echo "beat_accuracy: $score not found (needs ../shared beside the checkout)" >&2; exit 1; }
command -v sox >/dev/null || { echo "beat_accuracy: sox is not installed" >&2; exit 1; }

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The 5-minute stereo WAV: the first corpus files back to back, cut to 5 min.
mapfile -t parts < <(ls "$corpus"/*.flac "$corpus"/*.ogg "$corpus"/*.wav 2>/dev/null | head -n 10)
sox "${parts[@]}" -r 44100 -c 2 -b 16 "$work/five_min.wav" trim 0 300
long_s=$(soxi -D "$work/five_min.wav")

# Best-of-3 wall and CPU (user+sys) seconds of a command on the long file.
# On a shared machine the wall time includes waiting for a core; CPU time is
# what one core spends.
time_cmd() {
  local cmd=${1//\{wav\}/$work/five_min.wav} best=nan cpu=nan
  for _ in 1 2 3; do
    if ! /usr/bin/time -f "%e %U %S" -o "$work/t" bash -c "$cmd" >/dev/null 2>&1; then echo "nan nan"; return; fi
    read -r wall user sys <"$work/t"
    if [[ $best == nan ]] || (( $(echo "$wall < $best" | bc -l) )); then best=$wall; cpu=$(echo "$user + $sys" | bc -l); fi
  done
  echo "$best $cpu"
}

names=()
for spec in "committee|$COMMITTEE_BEATS|$COMMITTEE_TEMPO" "learned|$LEARNED_BEATS|$LEARNED_TEMPO" "causal|$CAUSAL_BEATS|$CAUSAL_TEMPO" "multifeature|$MF_BEATS|$MF_TEMPO" "paper|$PAPER_BEATS|$PAPER_TEMPO" "aubio|$AUBIO_BEATS|$AUBIO_TEMPO"; do
  IFS='|' read -r name beats tempo <<<"$spec"
  [[ " $SKIP " == *" $name "* ]] && continue
  names+=("$name")
  echo "== $name: $beats" >&2
  "$python" "$score" "$corpus" --name "$name" --beats "$beats" --tempo "$tempo" --json "$work/$name.json" \
    2>"$work/$name.log" | grep -v '^SUMMARY' || true
  time_cmd "$beats" >"$work/$name.time"
  echo
done
# The committee runs its members in threads when a core is free; its time on
# one core (taskset: the command sees one CPU and stays serial) is the
# "x real time on one core" figure. The same beats, so the same accuracy.
if [[ " ${names[*]} " == *" committee "* ]] && command -v taskset >/dev/null; then
  time_cmd "taskset -c 0 $COMMITTEE_BEATS" >"$work/committee@1cpu.time"
  cp "$work/committee.json" "$work/committee@1cpu.json" 2>/dev/null || true
  names+=("committee@1cpu")
fi

"$python" - "$work" "$long_s" "${names[@]}" <<'EOF'
import json, math, sys
work, long_s, names = sys.argv[1], float(sys.argv[2]), sys.argv[3:]
keys = ["F", "CMLt", "AMLt", "Cemgil", "acc1", "acc2"]
print(f"# beat tracking: accuracy on the corpus, speed on a {long_s / 60:.0f}-minute 44.1 kHz stereo WAV (decode included)")
print("tracker".ljust(14) + "".join(k.rjust(8) for k in keys) + "wall_s".rjust(9) + "x_rt".rjust(8) + "cpu_s".rjust(8) + "x_rt_cpu".rjust(10))
for n in names:
    try:
        s = json.load(open(f"{work}/{n}.json"))["summary"]
    except (OSError, ValueError, KeyError):
        s = {}
    t, c = (float(v) for v in (open(f"{work}/{n}.time").read().split() + ["nan", "nan"])[:2])
    rt = lambda d: long_s / d if d == d and d > 0 else math.nan
    print(n.ljust(14) + "".join(f"{s.get(k, math.nan):8.3f}" for k in keys) + f"{t:9.3f}{rt(t):8.1f}{c:8.3f}{rt(c):10.1f}")
EOF
