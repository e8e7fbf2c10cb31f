#!/usr/bin/env bash
# Checks that every module includes only the modules docs/ARCHITECTURE.md lets it include (those
# above it): util <- hanim <- capture <- calib <- synth, solve <- pipeline <- report <- bench <- tools.
# Prints each include that breaks the order and exits 1; tests/ may include anything.
set -euo pipefail
cd "$(dirname "$0")/.."
declare -A allowed=(
  [util]="util"
  [hanim]="util hanim"
  [capture]="util capture"
  [calib]="util capture calib"
  [synth]="util hanim capture calib synth"
  [solve]="util hanim capture calib solve"
  [pipeline]="util hanim capture calib synth solve pipeline"
  [report]="util hanim capture calib synth solve pipeline report"
  [bench]="util hanim capture calib synth solve pipeline report bench"
  [tools]="util hanim capture calib synth solve pipeline report bench tools"
)
bad=0
for module in "${!allowed[@]}"; do
  while IFS=: read -r file line include; do
    used=$(sed -E 's/^#include "([a-z_]+)\/.*/\1/' <<<"$include")
    if [[ " ${allowed[$module]} " != *" $used "* ]]; then
      echo "check-layers: $file:$line: $module includes $used ($include); docs/ARCHITECTURE.md's order forbids it" >&2
      bad=1
    fi
  done < <(git grep -n -E '^#include "[a-z_]+/' -- "$module/*.h" "$module/*.cc" "$module/*.in" || true)
done
[ "$bad" = 0 ] && echo "check-layers: every module includes only the modules above it"
exit "$bad"
