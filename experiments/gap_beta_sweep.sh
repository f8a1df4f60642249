#!/usr/bin/env bash
# The Levenberg-Marquardt term beta against the Gauss-Newton step's overshoot (docs/gap.md, "The
# Levenberg-Marquardt term"): one plan's (--preset=one_plan) grid (4.8 s) and the 8.64 s horizon with two plans, each with
# the betas given, on the 55 maneuvers of docs/gap.md, "The horizon on 55 maneuvers" (the paper's 48
# test signals and the double lane change at 40-100 km/h), SM on the ideal plant, each against the
# better of two 12 ms optima (cms_offline's start and one plan's run). Writes one CSV per setup
# (with one plan's own rows beside, and the command's chatter, CommandChatter), OUT_DIR/beta.md
# (scripts/gap_table.py --summary) and OUT_DIR/beta_by_reference.md. The gaps do not depend on the
# machine's load.
# Usage: bash experiments/gap_beta_sweep.sh [OUT_DIR] [BETA ...] (default: 0.01 0.03 0.1 0.3 1)
# Needs a build (bash scripts/setup.sh); the optima are solved once and kept in OUT_DIR/yardsticks (the
# same cache as experiments/gap_horizon_sweep.sh with the same OUT_DIR).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/gap_beta}
shift || true
betas=${*:-0.01 0.03 0.1 0.3 1}
bin=build/bin
mkdir -p "$out/refs"
[ -d "$out/refs/battery" ] || "$bin/cms_signal" --battery --out_dir="$out/refs/battery" > /dev/null
references="$(ls "$out"/refs/battery/*.h5 | paste -sd,),dlc:40,dlc:50,dlc:60,dlc:70,dlc:80,dlc:90,dlc:100"
files=()
run() {  # NAME KEYS
  if ! "$bin/cms_gap_study" --references="$references" --variants=one_plan --custom_preset=one_plan --custom="$2" --pairs=sm:ideal \
      --yardstick_restart --restart_variant=one_plan --yardstick_dir="$out/yardsticks" --out="$out/$1.csv" \
      --progress=false > "$out/$1.log"; then
    echo "gap_beta_sweep: $1 had a fallback, a limit violation or an optimum that did not converge" \
         "(its rows are in $out/$1.csv; cms_gap_study's messages above)" >&2
  fi
  files+=("$out/$1.csv")
}
for b in $betas; do
  run "beta$b" "levenberg_marquardt = $b"
  run "two_plans60_beta$b" "horizon = 132;coarse_stages = 60;alternative_plan.enabled = 1;levenberg_marquardt = $b"
done
/usr/bin/python3 scripts/gap_table.py --summary "${files[@]}" > "$out/beta.md"
/usr/bin/python3 scripts/gap_table.py "${files[@]}" > "$out/beta_by_reference.md"
echo "wrote $out/beta.md and $out/beta_by_reference.md"
