#!/usr/bin/env bash
# Installs the dependencies (Debian 12 packages) and builds hanimcap.
# Usage: scripts/build.sh [release|asan]   (default release: build/; asan: build-asan/)
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"
./scripts/setup-deps.sh
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" -- -j"$(nproc)"
