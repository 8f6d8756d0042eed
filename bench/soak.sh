#!/usr/bin/env bash
# Long runs: does anything drift or grow?
#  1. live: `robodance live --dance` fed LIVE_MIN minutes of music (six
#     tempos, synthesised with known beats, joined) at SPEED times real speed:
#     resident memory sampled every second (growth after the first minute of
#     audio), CPU per second of audio, the live beats against the truth and
#     against the offline tracker on the same audio per 10-minute stretch
#     (a drift shows as a median offset that grows), every move on time
#     (it starts on its beat and was chosen ahead of it).
#  2. ROS: ROS_MIN minutes of real-time dance through the ROS backend against
#     the simulated Baxter (bench/ros_latency_bench.cpp: a private rosmaster,
#     sim-robot in a child process, real TCP), memory of both sampled.
#   bench/soak.sh [LIVE_MIN=60] [ROS_MIN=30] [SPEED=20]     (after cmake --build --preset release)
# LIVE_MIN=0 or ROS_MIN=0 skips that run; the live run takes LIVE_MIN/SPEED minutes.
set -euo pipefail
cd "$(dirname "$0")/.."
live_min=${1:-60} ros_min=${2:-30} speed=${3:-20}
rd=build/release/robodance
ros_bench=build/release/bench/robodance_bench_ros_latency
[[ -x $rd ]] || { echo "soak: $rd not built (cmake --build --preset release)" >&2; exit 1; }
work=$(mktemp -d /tmp/robodance-soak.XXXXXX)
trap 'rm -rf "$work"' EXIT

# Samples the resident memory [kB] of PID (and its children) every second into FILE,
# as "seconds_since_start rss_kB", until PID ends.
sample_rss() {
  local pid=$1 out=$2 t0
  t0=$(date +%s.%N)
  while kill -0 "$pid" 2>/dev/null; do
    local kb=0
    for p in $pid $(pgrep -P "$pid" || true); do
      kb=$((kb + $(awk '/^VmRSS/ {print $2}' /proc/$p/status 2>/dev/null || echo 0)))
    done
    awk -v a="$(date +%s.%N)" -v b="$t0" -v kb="$kb" 'BEGIN {printf "%.2f %d\n", a - b, kb}' >>"$out"
    sleep 1
  done
}

if [[ $live_min != 0 ]]; then
echo "== live: $live_min min of music at ${speed}x real speed =="
segment_s=$((live_min * 60 / 6))
parts=()
offset=0
: >"$work/truth.beats"
for bpm in 92 104 118 128 140 110; do
  "$rd" example -o "$work/part$bpm.wav" --bpm $bpm --duration $segment_s --seed $bpm --beats "$work/part$bpm.beats" >/dev/null
  awk -v o=$offset '{printf "%.6f\n", $1 + o}' "$work/part$bpm.beats" >>"$work/truth.beats"
  parts+=("$work/part$bpm.wav")
  offset=$((offset + segment_s))
done
sox "${parts[@]}" "$work/music.wav"
rm -f "${parts[@]}"
duration_s=$((segment_s * 6))

start=$(date +%s.%N)
/usr/bin/time -f "%U %S %M" -o "$work/time.txt" \
  "$rd" live --input "$work/music.wav" --speed "$speed" --dance --precompute --format json \
  --log "$work/session.jsonl" >"$work/live.jsonl" 2>"$work/live.err" &
live_pid=$!
sleep 0.2
sample_rss "$(pgrep -P $live_pid || echo $live_pid)" "$work/rss_live.txt" &
wait $live_pid || { echo "soak: live failed:" >&2; tail -5 "$work/live.err" >&2; exit 1; }
wall=$(awk -v a="$(date +%s.%N)" -v b="$start" 'BEGIN {print a - b}')
wait
"$rd" beats "$work/music.wav" -o "$work/offline.beats" 2>/dev/null

/usr/bin/python3 - "$work" "$duration_s" "$speed" "$wall" "$segment_s" <<'PY'
import json, sys, numpy as np
work, duration, speed, wall, step = sys.argv[1], *map(float, sys.argv[2:6])
user, sys_s, maxrss = open(f"{work}/time.txt").read().split()[-3:]
cpu = float(user) + float(sys_s)
truth = np.loadtxt(f"{work}/truth.beats")
def beats_of(path):
    out = []
    for line in open(path):
        line = line.strip()
        if not line: continue
        try: out.append(float(line.split()[0]))
        except ValueError: pass
    return np.array(out)
offline = beats_of(f"{work}/offline.beats")
live = np.array([json.loads(l)["beat"] for l in open(f"{work}/live.jsonl") if l.startswith('{"beat"')])
moves = [o for o in map(json.loads, open(f"{work}/session.jsonl")) if "move" in o]
def f_measure(est, ref, tol=0.07):
    if len(est) == 0 or len(ref) == 0: return 0.0
    used = np.zeros(len(ref), bool); hit = 0
    for e in est:
        i = np.searchsorted(ref, e); best = -1; bd = tol
        for j in (i - 1, i):
            if 0 <= j < len(ref) and not used[j] and abs(ref[j] - e) <= bd: best, bd = j, abs(ref[j] - e)
        if best >= 0: used[best] = True; hit += 1
    p, r = hit / len(est), hit / len(ref)
    return 2 * p * r / (p + r) if p + r else 0.0
def offset_ms(est, ref):
    if len(est) == 0 or len(ref) == 0: return float("nan")
    i = np.clip(np.searchsorted(ref, est), 1, len(ref) - 1)
    near = np.where(np.abs(ref[i - 1] - est) < np.abs(ref[i] - est), ref[i - 1], ref[i])
    return 1e3 * float(np.median(est - near))
print(f"{'BPM':>4} {'stretch [min]':<14} {'live F vs truth':>15} {'offset [ms]':>12} {'live F vs offline':>18} {'offset [ms]':>12} {'offline F vs truth':>19}")
t = 0.0
bpms = [92, 104, 118, 128, 140, 110]
while t < duration - 1:
    sel = lambda b: b[(b >= t + 5) & (b < t + step - 5)]  # a tempo change at each join
    l, tr, off = sel(live), sel(truth), sel(offline)
    print(f"{bpms[int(t // step)]:>4} {t/60:6.1f}-{(t+step)/60:<7.1f} {f_measure(l, tr):15.3f} {offset_ms(l, tr):12.1f} {f_measure(l, off):18.3f} {offset_ms(l, off):12.1f} {f_measure(off, tr):19.3f}")
    t += step
rss = np.loadtxt(f"{work}/rss_live.txt", ndmin=2)
audio_t = rss[:, 0] * speed
after1 = rss[(audio_t >= 60) & (rss[:, 1] > 0), 1]  # 0: the process had ended
on_beat = sum(1 for m in moves if abs(m["start"] - m["on_beat"]) < 1e-3)
ahead = sum(1 for m in moves if m["scheduled_at"] < m["start"])
plus2 = sum(1 for m in moves if m.get("reward", 0) >= 2)
print(f"audio {duration/60:.0f} min in {wall:.0f} s ({duration/wall:.1f}x real time); CPU {cpu:.1f} s = {1e3*cpu/duration:.2f} ms per s of audio")
if len(after1):
    print(f"resident memory: {after1[0]/1024:.1f} MB after the first minute of audio, {after1.max()/1024:.1f} MB at most, "
          f"{after1[-1]/1024:.1f} MB at the end: growth {(after1.max()-after1[0])/1024:.1f} MB")
late = np.array([m["start"] - m["on_beat"] for m in moves])
print(f"moves: {len(moves)}, starting on their beat {on_beat} (the others at the end of the move before: "
      f"median {1e3*np.median(late[late >= 1e-3]) if (late >= 1e-3).any() else 0:.0f} ms later), "
      f"chosen ahead of their start {ahead}, +2 {plus2}")
PY
fi

if [[ $ros_min != 0 ]]; then
  if [[ ! -x $ros_bench ]]; then
    echo "soak: $ros_bench not built (ROS 1 missing?): no ROS run" >&2
    exit 0
  fi
  moves=$((ros_min * 60 / 2))  # 2 s moves: 4 beats at 120 BPM
  echo "== ROS: $ros_min min of real-time dance ($moves moves) against sim-robot =="
  "$ros_bench" --moves $moves --bpm 120 >"$work/ros.txt" 2>&1 &
  ros_pid=$!
  sample_rss "$ros_pid" "$work/rss_ros.txt" &
  wait $ros_pid || { cat "$work/ros.txt" >&2; exit 1; }
  wait
  cat "$work/ros.txt"
  /usr/bin/python3 - "$work/rss_ros.txt" <<'PY'
import sys, numpy as np
rss = np.loadtxt(sys.argv[1], ndmin=2)
after1 = rss[(rss[:, 0] >= 60) & (rss[:, 1] > 0), 1]  # 0: the process had ended
if len(after1):
    # (the end is not shown: the robot child is stopped first, so the last samples are the backend alone)
    print(f"resident memory (backend + sim-robot): {after1[0]/1024:.1f} MB after the first minute, "
          f"{after1.max()/1024:.1f} MB at most: growth {(after1.max()-after1[0])/1024:.1f} MB")
PY
fi
