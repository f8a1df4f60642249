#!/usr/bin/env bash
# Levers on top of one plan (--preset=one_plan), measured on many maneuvers (docs/gap.md, "The levers on 55 maneuvers"):
# each setup below against one plan on the 55 maneuvers of docs/gap.md, "The horizon on 55 maneuvers"
# (the paper's 48 test signals and the double lane change at 40-100 km/h), then on the 12 maneuvers that
# no choice was made on (experiments/two_plans_study.sh, part 2), SM on the ideal plant, each against
# the better of two 12 ms optima (cms_offline's start and one plan's run). Writes OUT_DIR/levers55.md
# and OUT_DIR/levers_fresh.md (scripts/gap_table.py --summary) and the gaps per maneuver beside them.
# The setups:
#   fine32, fine48, fine64
#                      32, 48 and 64 stages of 12 ms first (one plan has 16), the same 4.8 s;
#                      fine48 is --preset=one_plan48
#   terminal_velocity  Table III's terminal velocity weight 10 -> 1 with |v_N| <= v_max
#   sqp2, sqp3         two and three Gauss-Newton iterations a cycle, time for all
#   two_plans48, two_plans62, two_plans72, two_plans86
#                      two plans (docs/online.md, "Two plans") on 4.8 s (one plan's grid), 6.24 s,
#                      7.20 s and 8.64 s horizons, the second plan on one thread
#   two_plans86_fine48 two plans on 8.64 s with 48 stages of 12 ms first: --preset=two_plans
#   wrist_washout      another problem: the washout weights of axes 4 and 6 halved (0.2 -> 0.1) for the
#                      controller and the yardstick alike (cms_gap_study --problem), one plan and the
#                      default (docs/gap.md, "The wrist's washout weight")
# The gaps do not depend on the machine's load; the step times do.
# Usage: bash experiments/gap_levers55.sh [OUT_DIR [SETUP ...]] (default: every setup; the tables cover
# every setup whose CSVs are in OUT_DIR)
# Needs a build (bash scripts/setup.sh); the optima are solved once and kept in OUT_DIR/yardsticks and
# OUT_DIR/yardsticks_fresh (the first the same cache as experiments/gap_horizon_sweep.sh with that OUT_DIR).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/gap_levers55}
shift || true
only=" $* "
bin=build/bin
source experiments/maneuvers.sh
battery55=$(battery55_references "$out" "$bin")
fresh12=$(fresh12_references "$out" "$bin")
terminal="v_max_terminal = 1.47, 1.18, 0.975, 1.18, 1.3, 1.3, 2.053, 0.01;w_v_terminal = 1, 1, 1, 1, 1, 1, 1, 5000"
two="alternative_plan.enabled = 1"
wrist="w_q = 0.12, 0, 0.2, 0.2, 0.1, 0.2, 0.1, 100"
setups=(
  "fine32|fine_stages = 32;horizon = 104"
  "fine48|fine_stages = 48;horizon = 116"
  "fine64|fine_stages = 64;horizon = 128"
  "terminal_velocity|$terminal"
  "sqp2|rti.max_sqp_iterations = 2;rti.preparation_budget = 10"
  "sqp3|rti.max_sqp_iterations = 3;rti.preparation_budget = 10"
  "two_plans48|$two"
  "two_plans62|horizon = 107;coarse_stages = 35;$two"
  "two_plans72|horizon = 117;coarse_stages = 45;$two"
  "two_plans86|horizon = 132;coarse_stages = 60;$two"
  "two_plans86_fine48|fine_stages = 48;horizon = 156;coarse_stages = 60;$two"
)
for set in 55 fresh; do
  references=$battery55; yardsticks="$out/yardsticks"
  [ "$set" = 55 ] || { references=$fresh12; yardsticks="$out/yardsticks_fresh"; }
  files=()
  for s in "${setups[@]}"; do
    name=${s%%|*}
    if [ "$only" != "  " ] && [[ "$only" != *" $name "* ]]; then
      [ -f "$out/${set}_$name.csv" ] && files+=("$out/${set}_$name.csv")
      continue
    fi
    if ! "$bin/cms_gap_study" --references="$references" --variants=one_plan --custom_preset=one_plan --custom="${s#*|}" --pairs=sm:ideal \
        --yardstick_restart --restart_variant=one_plan --yardstick_dir="$yardsticks" --out="$out/${set}_$name.csv" \
        --progress=false > "$out/${set}_$name.log"; then
      echo "gap_levers55: $name on the $set had a fallback, a limit violation or an optimum that did not" \
           "converge (its rows are in $out/${set}_$name.csv; cms_gap_study's messages above)" >&2
    fi
    files+=("$out/${set}_$name.csv")
  done
  # The other problem: its own optima (cached apart under a tag of the keys), one plan and the default.
  if [ "$only" = "  " ] || [[ "$only" == *" wrist_washout "* ]]; then
    if ! "$bin/cms_gap_study" --references="$references" --variants=one_plan,default --problem="$wrist" --pairs=sm:ideal \
        --yardstick_restart --restart_variant=one_plan --yardstick_dir="$yardsticks" --out="$out/${set}_wrist_washout.csv" \
        --progress=false > "$out/${set}_wrist_washout.log"; then
      echo "gap_levers55: wrist_washout on the $set had a fallback, a limit violation or an optimum that did not" \
           "converge (its rows are in $out/${set}_wrist_washout.csv)" >&2
    fi
  fi
  [ -f "$out/${set}_wrist_washout.csv" ] && files+=("$out/${set}_wrist_washout.csv")
  summary=levers55; [ "$set" = 55 ] || summary=levers_fresh
  /usr/bin/python3 scripts/gap_table.py --summary "${files[@]}" > "$out/$summary.md"
  /usr/bin/python3 scripts/gap_table.py "${files[@]}" > "$out/${summary}_by_reference.md"
done
echo "wrote $out/levers55.md and $out/levers_fresh.md"
