#!/usr/bin/env bash
# The tag-detection benchmark of docs/BENCHMARKS.md: renders its sessions into out/bench/ (once;
# the same seed gives the same bytes) and compares hanimcap's detector with plain apriltag 3.3 and
# OpenCV's aruco on each, against the rendered truth.
# Usage: scripts/bench-detect.sh   (after scripts/build.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
hanimcap=./build/tools/hanimcap
mkdir -p out/bench
render() {  # name, then render flags
  local name=$1
  shift
  [ -f "out/bench/$name/truth/tags.jsonl" ] || { rm -rf "out/bench/$name"; "$hanimcap" render --seed 1 --out "out/bench/$name" "$@"; }
}
# 4 cameras 1280x720 at 60 fps, 2 m from the subject (tags of 16-40 px), arms raised and lowered.
render arms-close4 --motion arms --rig calib/rigs/close4.yaml --markers default --fps 60 --seconds 4 \
  --noise 2 --shot-noise 0 --jpeg-quality 90
# The same frames without noise or compression: the refinement's own accuracy.
render arms-close4-clean --motion arms --rig calib/rigs/close4.yaml --markers default --fps 60 --seconds 4 \
  --noise 0 --shot-noise 0 --raw
# The motion-capture room of the solver benchmark: 3 x 3 m, tags of 9-16 px (mostly under the
# benchmark's 16 px visibility threshold).
render walk-studio4 --motion walk --rig calib/rigs/studio4.yaml --markers default --fps 60 --seconds 4 \
  --noise 2 --shot-noise 0 --jpeg-quality 90
for s in arms-close4 arms-close4-clean walk-studio4; do
  echo "== $s" >&2
  "$hanimcap" bench detect "out/bench/$s" --table "$@"
done
