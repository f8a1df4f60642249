#!/usr/bin/env bash
# The exchange's confirmations (docs/gap.md): --preset=two_plans as it is (the exchange at the first
# compared cycle in which the second plan is lower by the margin) against the same with KEYS (default:
# ten confirmations in a row, a lead of 20 % taken at once), both plans on one thread (independent of
# the load), SM on the ideal plant and AM on the vibrating plant, on
#   1. the study's eight references (experiments/gap_study.sh), against cms_offline's 12 ms optimum;
#   2. the 12 maneuvers that no choice was made on (experiments/maneuvers.sh) and
#   3. the 55 maneuvers of docs/gap.md, "The horizon on 55 maneuvers", each against the better of
#      cms_offline's 12 ms optimum and the one started from one plan's run (--preset=one_plan runs too).
# Then the tables (scripts/gap_table.py): OUT_DIR/{study,fresh,b55}_{sm,am}.md and *_summary.md.
# Usage: bash experiments/exchange_confirmations.sh [OUT_DIR] [KEYS]
# Needs a build (bash scripts/setup.sh); the 12 ms optima are solved once and kept in OUT_DIR/yardsticks
# (about an hour on two cores the first time, SM and AM in parallel).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/exchange_confirmations}
keys=${2:-"alternative_plan.confirmations = 10;alternative_plan.immediate_margin = 0.2"}
bin=build/bin
mkdir -p "$out/refs" "$out/yardsticks/single"
source experiments/maneuvers.sh
[ -f "$out/refs/city60.h5" ] || "$bin/cms_signal" --bundled --out="$out/refs/city60.h5" > /dev/null
[ -f "$out/refs/city332.h5" ] || "$bin/make_long_reference" --duration=332 --out="$out/refs/city332.h5" > /dev/null
battery55=$(battery55_references "$out" "$bin")
fresh12=$(fresh12_references "$out" "$bin")
b="$out/refs/battery"
study="$out/refs/city60.h5,dlc:80,dlc:60,$b/f_x_pulse_A4_D3.h5,$b/f_x_doublet_A4_D1.h5,$b/f_y_pulse_A4_D3.h5"
study="$study,$b/f_y_doublet_A4_D1.h5,$out/refs/city332.h5"
run() {  # NAME PAIR REFERENCES [flags]
  local name=$1 pair=$2 refs=$3
  shift 3
  "$bin/cms_gap_study" --references="$refs" --custom_preset=two_plans --custom="$keys" --pairs="$pair" \
    --out="$out/${name}_${pair%%:*}.csv" --progress=false "$@" > "$out/${name}_${pair%%:*}.log"
}
# The pairs in parallel: they write different optima (the model is in the file name).
pids=()
for pair in sm:ideal am:vibration; do
  (
    set -e
    run study "$pair" "$study" --variants=two_plans --yardstick_dir="$out/yardsticks/single"
    run fresh "$pair" "$fresh12" --variants=one_plan,two_plans --yardstick_restart --restart_variant=one_plan \
      --yardstick_dir="$out/yardsticks"
    run b55 "$pair" "$battery55" --variants=one_plan,two_plans --yardstick_restart --restart_variant=one_plan \
      --yardstick_dir="$out/yardsticks"
  ) &
  pids+=($!)
done
for pid in "${pids[@]}"; do
  wait "$pid" || { echo "exchange_confirmations.sh: a cms_gap_study run failed (its log in $out)" >&2; exit 1; }
done
for name in study fresh b55; do
  for model in sm am; do
    /usr/bin/python3 scripts/gap_table.py "$out/${name}_$model.csv" > "$out/${name}_$model.md"
    /usr/bin/python3 scripts/gap_table.py --summary "$out/${name}_$model.csv" > "$out/${name}_${model}_summary.md"
  done
done
echo "wrote $out/{study,fresh,b55}_{sm,am}.md and *_summary.md"
