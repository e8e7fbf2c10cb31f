#!/usr/bin/env bash
# Re-renders the bundled recordings in tests/recordings/ (the same seed gives the same bytes).
# Usage: scripts/make-recordings.sh   (after scripts/build.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
hanimcap=./build/tools/hanimcap
rm -rf tests/recordings/walk3
# 3 cameras 640x480 at 30 fps, 2 s of walking, a subject drawn from the seed, webcam-like noise.
"$hanimcap" render --motion walk --rig calib/rigs/trio640.yaml --markers hanim/markers/default-loa1.yaml \
  --seconds 2 --fps 30 --seed 1 --noise 2 --jpeg-quality 80 --out tests/recordings/walk3
du -sh tests/recordings/*
