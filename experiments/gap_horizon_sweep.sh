#!/usr/bin/env bash
# The horizon's length against the wrist's ways (docs/gap.md, "The horizon on 55 maneuvers"): one plan (--preset=one_plan)
# and one plan with more coarse stages of 96 ms (5.28 s to 12.48 s) on the paper's 48 test signals and
# the double lane change at 40-100 km/h, SM on the ideal plant, each against the better of two 12 ms
# optima (cms_offline's start and one plan's run: --yardstick_restart --restart_variant=one_plan), then
# a summary table (scripts/gap_table.py --summary); then the 8.64 s horizon with two plans
# (alternative_plan.enabled = 1, docs/online.md "Two plans"), with and without the wait for a distinct
# mirror. The gaps do not depend on the machine's load.
# Usage: bash experiments/gap_horizon_sweep.sh [OUT_DIR] [COARSE_STAGES ...] (default: 25 30 35 40 45 50 60 80 100)
# Needs a build (bash scripts/setup.sh); the optima are solved once and kept in OUT_DIR/yardsticks.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/gap_horizon}
shift || true
counts=${*:-25 30 35 40 45 50 60 80 100}
bin=build/bin
mkdir -p "$out/refs"
source experiments/maneuvers.sh
references=$(battery55_references "$out" "$bin")
files=()
for c in $counts; do
  # One plan's 16 fine and 56 stages of 48 ms, then c coarse stages of 96 ms.
  "$bin/cms_gap_study" --references="$references" --variants=one_plan --custom_preset=one_plan --custom="horizon = $((72 + c));coarse_stages = $c" \
    --pairs=sm:ideal --yardstick_restart --restart_variant=one_plan --yardstick_dir="$out/yardsticks" \
    --out="$out/coarse$c.csv" --progress=false > "$out/coarse$c.log"
  files+=("$out/coarse$c.csv")
done
# Two plans on the 8.64 s horizon (60 coarse stages); then with the second plan started at the checks
# without waiting for a distinct mirror (alternative_plan.wait_for_distinct_mirror = 0).
for wait in 1 0; do
  name=two_plans60; [ "$wait" = 1 ] || name=two_plans60_at_checks
  "$bin/cms_gap_study" --references="$references" --variants=one_plan --custom_preset=one_plan \
    --custom="horizon = 132;coarse_stages = 60;alternative_plan.enabled = 1;alternative_plan.wait_for_distinct_mirror = $wait" \
    --pairs=sm:ideal --yardstick_restart --restart_variant=one_plan --yardstick_dir="$out/yardsticks" \
    --out="$out/$name.csv" --progress=false > "$out/$name.log"
  files+=("$out/$name.csv")
done
/usr/bin/python3 scripts/gap_table.py --summary "${files[@]}" > "$out/sweep.md"
/usr/bin/python3 scripts/gap_table.py "${files[@]}" > "$out/sweep_by_reference.md"
echo "wrote $out/sweep.md and $out/sweep_by_reference.md"
