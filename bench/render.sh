#!/usr/bin/env bash
# The renderer's speed through each headless OpenGL, side by side (a process
# renders through one only, so the bench runs once per library).
#   bench/render.sh [seconds_of_video]     (after cmake --build --preset release)
set -euo pipefail
cd "$(dirname "$0")/.."
bench=build/release/bench/robodance_bench_render
[ -x "$bench" ] || { echo "bench/render.sh: $bench not built (cmake --build --preset release)" >&2; exit 1; }
for gl in egl osmesa; do
  "$bench" "${1:-4}" "$gl"
done
