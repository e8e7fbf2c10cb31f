#!/usr/bin/env bash
# Installs the dependencies, builds hanimcap and runs every test with ctest.
# Usage: scripts/test.sh [--sanitize]   (--sanitize: the AddressSanitizer + UBSan build)
set -euo pipefail
cd "$(dirname "$0")/.."
preset=release
[ "${1:-}" = "--sanitize" ] && preset=asan
./scripts/build.sh "$preset"
ctest --preset "$preset"
