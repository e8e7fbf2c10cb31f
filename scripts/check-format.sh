#!/usr/bin/env bash
# Checks that every C++ file git tracks is as clang-format (Debian 12's, version 14) writes it with
# the repository's .clang-format. Usage: scripts/check-format.sh [--fix]   (--fix: rewrite in place)
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(git ls-files '*.cc' '*.h')
if [ "${1:-}" = "--fix" ]; then
  clang-format -i "${files[@]}"
  exit 0
fi
if ! clang-format --dry-run -Werror "${files[@]}"; then
  echo "check-format: the files above differ from clang-format's layout; run scripts/check-format.sh --fix" >&2
  exit 1
fi
echo "check-format: ${#files[@]} files as clang-format writes them"
