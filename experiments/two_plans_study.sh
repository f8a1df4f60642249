#!/usr/bin/env bash
# Two plans on the 8.64 s horizon against one plan (--preset=one_plan) (docs/gap.md, "Two plans"), beyond the SM sweep of
# experiments/gap_horizon_sweep.sh:
#   1. the 55 maneuvers of that sweep (the paper's 48 test signals, the double lane change at 40-100 km/h)
#      AM on the vibrating plant, against the better of two 12 ms optima (the second from one plan's run);
#   2. 12 maneuvers that no test, no lever and no sweep uses (amplitudes and durations between the
#      battery's, lane changes at 45, 65 and 85 km/h), SM on the ideal plant, the same yardstick;
#   3. the study's eight references (experiments/gap_study.sh), SM ideal and AM vibration, against
#      cms_offline's 12 ms optimum, as in docs/results.md;
#   4. SM on the 55 and the 12 against the best of three 12 ms optima (the third from two plans' run).
# Two plans run on one thread here (alternative_plan.parallel = 0: the same commands, independent of the
# load); experiments/two_plans_timing.sh measures the step times. Then the tables (scripts/gap_table.py).
# Usage: bash experiments/two_plans_study.sh [OUT_DIR]
# Needs a build (bash scripts/setup.sh); the 12 ms optima are solved once and kept in OUT_DIR/yardsticks.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/two_plans_study}
bin=build/bin
two="horizon = 132;coarse_stages = 60;alternative_plan.enabled = 1"
mkdir -p "$out/refs"
[ -f "$out/refs/city60.h5" ] || "$bin/cms_signal" --bundled --out="$out/refs/city60.h5" > /dev/null
[ -f "$out/refs/city332.h5" ] || "$bin/make_long_reference" --duration=332 --out="$out/refs/city332.h5" > /dev/null
# 1.
source experiments/maneuvers.sh
battery55=$(battery55_references "$out" "$bin")
"$bin/cms_gap_study" --references="$battery55" --variants=one_plan --custom_preset=one_plan --custom="$two" --pairs=am:vibration \
  --yardstick_restart --restart_variant=one_plan --yardstick_dir="$out/yardsticks" --out="$out/am55.csv" \
  --progress=false > "$out/am55.log"
# 2.
fresh12=$(fresh12_references "$out" "$bin")
"$bin/cms_gap_study" --references="$fresh12" --variants=one_plan --custom_preset=one_plan --custom="$two" \
  --pairs=sm:ideal --yardstick_restart --restart_variant=one_plan --yardstick_dir="$out/yardsticks" \
  --out="$out/fresh.csv" --progress=false > "$out/fresh.log"
# 3.
b="$out/refs/battery"
study="$out/refs/city60.h5,dlc:80,dlc:60,$b/f_x_pulse_A4_D3.h5,$b/f_x_doublet_A4_D1.h5,$b/f_y_pulse_A4_D3.h5"
study="$study,$b/f_y_doublet_A4_D1.h5,$out/refs/city332.h5"
"$bin/cms_gap_study" --references="$study" --variants= --custom_preset=one_plan --custom="$two" --yardstick_dir="$out/yardsticks/single" \
  --out="$out/study.csv" --progress=false > "$out/study.log"
# 4. SM on the ideal plant on the 55 and the 12 maneuvers against the best of three 12 ms optima: from
#    cms_offline's start, from one plan's run and from the run of two plans (docs/gap.md, "Two plans").
"$bin/cms_gap_study" --references="$battery55" --variants=one_plan --custom_preset=one_plan --custom="$two" --pairs=sm:ideal \
  --yardstick_restart --restart_variant=one_plan,custom --yardstick_dir="$out/yardsticks" --out="$out/best3_55.csv" \
  --progress=false > "$out/best3_55.log"
"$bin/cms_gap_study" --references="$fresh12" --variants=one_plan --custom_preset=one_plan --custom="$two" \
  --pairs=sm:ideal --yardstick_restart --restart_variant=one_plan,custom --yardstick_dir="$out/yardsticks" \
  --out="$out/best3_fresh.csv" --progress=false > "$out/best3_fresh.log"
for name in am55 fresh best3_55 best3_fresh; do
  /usr/bin/python3 scripts/gap_table.py --summary "$out/$name.csv" > "$out/${name}_summary.md"
  /usr/bin/python3 scripts/gap_table.py "$out/$name.csv" > "$out/$name.md"
done
/usr/bin/python3 scripts/gap_table.py "$out/study.csv" > "$out/study.md"
echo "wrote $out/am55*.md, $out/fresh*.md, $out/best3_*.md and $out/study.md"
