#!/usr/bin/env bash
# The quick start: installs the dependencies, builds hanimcap, and runs its main job on the bundled
# default, writing into out/. Extra arguments go to `hanimcap demo`.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/build.sh release
./build/tools/hanimcap demo --out out "$@"
