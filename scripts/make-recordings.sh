#!/usr/bin/env bash
# Re-renders the bundled recordings in tests/recordings/ (the same seed gives the same bytes).
# Usage: scripts/make-recordings.sh   (after scripts/build.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
hanimcap=./build/tools/hanimcap
rm -rf tests/recordings/walk3 tests/recordings/calib3
# Both on the front3 rig: 3 webcams of 1280x720 at 30 fps in an arc in front of the subject, with
# webcam-like noise (2 DN) and MJPEG quality 75.
# The motion: 2 s of walking by a subject drawn from the seed.
"$hanimcap" render --motion walk --rig calib/rigs/front3.yaml --markers hanim/markers/default-loa1.yaml \
  --seconds 2 --fps 30 --seed 1 --noise 2 --jpeg-quality 75 --out tests/recordings/walk3
# The calibration: the A2 board held still 16 times in front of each camera and twice where each
# pair of cameras sees it, then laid on the floor; one frame kept per held pose, as a recorder that
# saves the still frames (the whole carried session would be 30 times larger).
"$hanimcap" render-board --board calib/boards/a2.yaml --rig calib/rigs/front3.yaml --views 16 --pair-views 2 \
  --seed 1 --noise 2 --jpeg-quality 75 --held-only --out tests/recordings/calib3
du -sh tests/recordings/*
