#!/usr/bin/env bash
# The quick start: installs the dependencies, builds hanimcap, and runs the whole pipeline on the
# bundled recordings (tests/recordings), writing into out/: the rig calibrated from the board session
# calib3, the subject calibrated from the motion session walk3, walk3 solved to X3D 4.0, BVH and
# JSON with an HTML report, and its accuracy against the rendered truth.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/build.sh release
h=./build/tools/hanimcap
rec=tests/recordings
mkdir -p out
"$h" calibrate "$rec/calib3" --board "$rec/calib3/board.yaml" --out out/rig.yaml --report out/calibration
"$h" calibrate-subject "$rec/walk3" --rig out/rig.yaml --out out/subject.yaml
"$h" solve "$rec/walk3" --rig out/rig.yaml --subject out/subject.yaml \
  --out out/walk3.x3d --out out/walk3.bvh --out out/walk3.json --report out/report
echo
echo "Accuracy of out/walk3.json against the recording's truth:"
"$h" eval "$rec/walk3" out/walk3.json --subject out/subject.yaml --table > out/walk3-accuracy.json
echo "(figures as JSON: out/walk3-accuracy.json; the report: out/report/index.html)"
