#!/usr/bin/env bash
# The default controller on a second set of 16 maneuvers that no test, lever or choice of the default
# used (docs/gap.md, "A second set of maneuvers not in the tests"): synthetic signals with amplitudes
# between the battery's and durations of 1.5 and 2.5 s, and the double lane change at 55, 75 and
# 95 km/h. One plan, the default and the default with two Gauss-Newton iterations for the second plan
# (the custom variant), SM on the ideal plant and AM on the vibrating one (one job each, on the two
# cores), each against the better of two 12 ms optima (cms_offline's start and one plan's run); then
# markdown tables of the tracking gaps and of the whole stage cost (scripts/gap_table.py).
# Usage: bash experiments/gap_second_set.sh [OUT_DIR]
# Needs a build (bash scripts/setup.sh). The 12 ms optima are solved once and kept in OUT_DIR/yardsticks.
# About 30 min on 2 cores. The gaps do not depend on the load (both plans on one thread).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/gap_second_set}
bin=${CMS_BUILD_DIR:-build}/bin
mkdir -p "$out"
# shellcheck source=experiments/maneuvers.sh
source experiments/maneuvers.sh
references=$(second16_references "$out" "$bin")
pids=()
for pair in sm:ideal am:vibration; do
  model=${pair%%:*}
  "$bin/cms_gap_study" --references="$references" --variants=one_plan,default --custom_preset=default \
    --custom="alternative_plan.max_sqp_iterations = 2;alternative_plan.preparation_budget = 10" \
    --pairs="$pair" --yardstick_restart --restart_variant=one_plan --yardstick_dir="$out/yardsticks" \
    --progress=false --out="$out/second16_$model.csv" > "$out/second16_$model.log" 2>&1 &
  pids+=($!)
done
for pid in "${pids[@]}"; do wait "$pid"; done
for model in sm am; do
  /usr/bin/python3 scripts/gap_table.py "$out/second16_$model.csv" > "$out/second16_$model.md"
  /usr/bin/python3 scripts/gap_table.py --summary "$out/second16_$model.csv" > "$out/second16_${model}_summary.md"
  /usr/bin/python3 scripts/gap_table.py --summary --gap=stage_cost_gap "$out/second16_$model.csv" \
    > "$out/second16_${model}_stage_cost.md"
done
echo "wrote $out/second16_{sm,am}{,_summary,_stage_cost}.md"
