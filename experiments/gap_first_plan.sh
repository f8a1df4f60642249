#!/usr/bin/env bash
# The first plan converged against the plain RTI start (docs/gap.md, "The first plan converged"): the
# default on the maneuver sets of docs/gap.md, SM on the ideal plant and AM on the vibrating one (one
# job each, on the two cores), once with the plain start (cms_gap_study --first_plan_max_iterations=1:
# one Gauss-Newton iteration from the plan at rest, for every variant) and once as it is (the first
# plan converged), both against the same optima: the better of cms_offline's start and one plan's run
# with the plain start (--yardstick_restart --restart_variant=one_plan), picked per maneuver by
# scripts/gap_against_optima.py, which prints a line per set and model (within 1.05 / 1.10 / 1.20, the
# worst gap, the geometric mean, every gap beyond 1.10) and writes the gaps to OUT_DIR/<set>_{plain,converged}.csv.
# Usage: bash experiments/gap_first_plan.sh [OUT_DIR] [SET...]
#   SET: battery55, fresh12, second16, lowspeed4 (experiments/maneuvers.sh); default all four.
# The study's eight references of the table's last row: bash experiments/gap_study.sh OUT --variants=default
# (add --first_plan_max_iterations=1 for the plain start), their gaps against cms_offline's optimum.
# Needs a build (bash scripts/setup.sh). The 12 ms optima are solved once and kept in OUT_DIR/yardsticks
# (most of the time; on 2 cores lowspeed4 took 10 min, fresh12 and second16 15 min each, battery55 was
# not timed). The gaps do not depend on the load (both plans on one thread).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/gap_first_plan}
shift || true
sets=("$@")
[ ${#sets[@]} -gt 0 ] || sets=(battery55 fresh12 second16 lowspeed4)
bin=${CMS_BUILD_DIR:-build}/bin
mkdir -p "$out"
# shellcheck source=experiments/maneuvers.sh
source experiments/maneuvers.sh
for set in "${sets[@]}"; do
  case $set in
    battery55 | fresh12 | second16 | lowspeed4) references=$("${set}_references" "$out" "$bin") ;;
    *) echo "gap_first_plan.sh: unknown set '$set' (battery55, fresh12, second16, lowspeed4)" >&2; exit 2 ;;
  esac
  pids=()
  for pair in sm:ideal am:vibration; do
    model=${pair%%:*}
    (
      # The plain start, and one plan's plain-start run as the second optimum's start.
      "$bin/cms_gap_study" --references="$references" --variants=one_plan,default --first_plan_max_iterations=1 \
        --pairs="$pair" --yardstick_restart --restart_variant=one_plan --yardstick_dir="$out/yardsticks" \
        --runs_dir="$out/runs_plain_$set" --progress=false --out="$out/${set}_plain_$model.study.csv"
      # The default as it is: the same optima, from the same directory.
      "$bin/cms_gap_study" --references="$references" --variants=default --pairs="$pair" \
        --yardstick_dir="$out/yardsticks" --runs_dir="$out/runs_converged_$set" --progress=false \
        --out="$out/${set}_converged_$model.study.csv"
    ) > "$out/${set}_$model.log" 2>&1 &
    pids+=($!)
  done
  for pid in "${pids[@]}"; do wait "$pid"; done
  for start in plain converged; do
    /usr/bin/python3 scripts/gap_against_optima.py "$out/runs_${start}_$set" "$out/yardsticks" "$out/${set}_$start.csv"
  done
done
