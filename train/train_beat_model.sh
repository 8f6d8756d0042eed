#!/usr/bin/env bash
# Rebuilds the shipped beat networks, data/beat_tcn.rdnn (offline) and
# data/beat_tcn_causal.rdnn (live), from data anyone can get: the MIDI
# corpora (Groove MIDI Dataset, POP909, OpenMSX, Freedoom; see README
# "Learned beat model") rendered with Debian's FluidSynth soundfonts.
#
#   train/train_beat_model.sh [MIDI_DIR] [WORK_DIR] [-- train_beat_model.py options]
#
# Fixed seeds throughout. On the 2-core development machine: rendering
# about 23 min (12.3 h of training and 1.6 h of held-out audio
# in WORK_DIR: 6 GB), features 30 s, then three networks, two side by side
# (one core each), about 85 min in all: the offline model is an ensemble of
# two 6-block networks (+-0.64 s; README "How far the offline network
# looks"), training seeds 1 and 2, 42 min each, joined by
# train/join_networks.py; the causal one has 10 blocks, training seed 4,
# 34 min (README "Causal networks": the best of three seeds on this render,
# by the development sets).
set -euo pipefail
cd "$(dirname "$0")/.."
midi=${1:-../shared/corpus/midi}
work=${2:-/tmp/robodance-train}
shift $(( $# > 2 ? 2 : $# ))
[[ ${1:-} == -- ]] && shift

# Training only: none of these is needed to build or run robodance.
PACKAGES=(python3-torch python3-numpy python3-mido fluidsynth sox ffmpeg
          fluid-soundfont-gm timgm6mb-soundfont musescore-general-soundfont-small
          fluidr3mono-gm-soundfont csound-soundfont)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -eq 0 ]; then SUDO=""; else SUDO="sudo"; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

cmake --preset release >/dev/null
cmake --build --preset release --target robodance_features
mkdir -p "$work"
/usr/bin/python3 train/render_midi.py --midi "$midi" --out "$work" --jobs 2 --seed 1 --hours-train 14
for split in train valid; do
  find "$work/$split" -name '*.wav' -print0 | xargs -0 -n 64 build/release/robodance_features "$work/$split"
done
offline() {  # offline SEED [options]: one member of the offline ensemble
  local seed=$1
  shift
  /usr/bin/python3 train/train_beat_model.py --data "$work" --out "$work/offline_$seed.rdnn" --layers 6 \
    --minutes 42 --seed "$seed" "$@" > "$work/train_offline_$seed.log" 2>&1
}
failed() { echo "train_beat_model: training failed, see $work/train_*.log" >&2; exit 1; }
offline 1 "$@" &
first=$!
/usr/bin/python3 train/train_beat_model.py --data "$work" --out data/beat_tcn_causal.rdnn --causal \
  --seed 4 --minutes 34 "$@" \
  > "$work/train_causal.log" 2>&1 &
causal=$!
wait $first && wait $causal || failed
offline 2 "$@" || failed
/usr/bin/python3 train/join_networks.py data/beat_tcn.rdnn "$work/offline_1.rdnn" "$work/offline_2.rdnn"
tail -n 1 "$work"/train_offline_*.log "$work/train_causal.log"
