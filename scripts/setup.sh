#!/usr/bin/env bash
# Installs every Debian 12 package robodance needs, by name, then configures
# and builds it. Safe to run again: apt and cmake only do what is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  # toolchain
  build-essential cmake ninja-build pkg-config
  # audio: decoding (libsndfile reads WAV/FLAC/Ogg/Opus/MP3 through mpg123;
  # FFmpeg what it does not: M4A/AAC, ALAC, WebM, WMA, AC-3, a video's audio),
  # resampling, FFT
  libsndfile1-dev libmpg123-dev libavformat-dev libavcodec-dev libswresample-dev libavutil-dev
  libsamplerate0-dev libfftw3-dev
  # maths, command line, JSON, drawing
  libeigen3-dev libcli11-dev nlohmann-json3-dev libcairo2-dev
  # robot description (reference URDF check)
  liburdfdom-dev
  # physics backend and offscreen video (MuJoCo 2.2.2, Mesa OSMesa/EGL, FFmpeg)
  libmujoco-dev libosmesa6-dev libegl-dev libgl-dev ffmpeg
  # ROS 1 (Debian's ros_comm) for the real robot and the simulated Baxter on ROS
  ros-core-dev python3-rosmaster python3-roslaunch libactionlib-dev libtrajectory-msgs-dev
  libsensor-msgs-dev libactionlib-msgs-dev python3-genmsg python3-gencpp
  # live audio input; jackd2 (its dummy driver and jack_metro) is the capture
  # device the live tests unplug (tests/support/jack_device.hpp)
  portaudio19-dev jackd2
  # tests and benchmarks; clang-14 with its sanitizer runtimes builds the fuzz
  # harnesses (libFuzzer) and the ThreadSanitizer preset
  libgtest-dev libgmock-dev libbenchmark-dev clang-14 libclang-rt-14-dev
  # reference tools for the benchmarks and fixtures (aubio, mir_eval, sox)
  aubio-tools python3-mir-eval python3-numpy sox
)

if [ "$(id -u)" -eq 0 ]; then SUDO=""; else SUDO="sudo"; fi
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  $SUDO apt-get update -qq
  # jackd2 asks whether to grant JACK real-time priority: no (the tests run it without).
  echo "jackd2 jackd/tweak_rt_limits boolean false" | $SUDO debconf-set-selections
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

if [ "${SETUP_NO_BUILD:-0}" != 1 ]; then
  cmake --preset release
  cmake --build --preset release
fi
