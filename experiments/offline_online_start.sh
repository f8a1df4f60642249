#!/usr/bin/env bash
# cms_offline from two starts (docs/offline.md, "A second start"): each of the paper's 48 test signals
# (cms_signal --battery) solved with --online_start, then a markdown table of the objective of eq. (11)
# from rest and from the online controller's run, the start kept, and the times.
# Usage: bash experiments/offline_online_start.sh [OUT_DIR] [cms_offline flags, e.g. --stage_steps=1]
# Needs a build (bash scripts/setup.sh). Run it alone on the machine for its times.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/offline_online_start}
shift || true
bin=build/bin
mkdir -p "$out/solutions"
[ -d "$out/refs" ] || "$bin/cms_signal" --battery --out_dir="$out/refs" > /dev/null
for f in "$out"/refs/*.h5; do
  name=$(basename "$f" .h5)
  # Exit code 1 (a start did not converge) is recorded in the file's status attributes, not fatal.
  "$bin/cms_offline" --reference="$f" --out="$out/solutions/$name.h5" --online_start --quiet "$@" \
    > "$out/solutions/$name.log" 2>&1 || [ $? -eq 1 ]
done
/usr/bin/python3 scripts/online_start_table.py "$out"/solutions/*.h5 > "$out/online_start.md"
echo "wrote $out/online_start.md"
