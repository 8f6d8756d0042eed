#!/usr/bin/env bash
# Music in, dance out, on a fresh Debian 12 machine: installs what is needed,
# builds, synthesises the bundled example track, finds its beats and tempo,
# lets the simulated Baxter learn to dance to it, and writes the results to out/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
rd=build/release/robodance
mkdir -p out
"$rd" example -o out/example.wav --bpm 100 --duration 30
echo "== beats and tempo of out/example.wav"
"$rd" tempo out/example.wav
"$rd" beats out/example.wav --format json -o out/beats.json
"$rd" plot out/example.wav -o out/figure2.png
echo "== Baxter learns (1000 moves) and dances"
"$rd" learn out/example.wav --moves 1000 --seed 1 -o out/q.json --csv out/q.csv --curve out/learning.png
# The varied policy (the default; tests/cli/cli_test.cpp runs these same steps:
# TheQuickStartDanceVisitsTenPosesOnTheBeat); --policy greedy is the paper's.
"$rd" dance out/example.wav --q out/q.json -o out/dance.json --trajectory out/trajectory.csv \
  --video out/dance.mp4 --size 640x360
echo "== wrote out/: example.wav beats.json figure2.png q.json q.csv learning.png dance.json trajectory.csv dance.mp4"
