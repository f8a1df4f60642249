#!/usr/bin/env bash
# The first plan started on the offline optimum of the controller's preview (docs/gap.md, "The first
# plan from the preview's optimum"): for every closed-loop run of the default in RUNS_DIR (cms_gap_study
# --runs_dir, VARIANT_REFERENCE_MODEL_PLANT.h5), the 12 ms optimum of what the controller sees at sample
# 0 (the reference's first 8.64 s, its last sample held for 10 s, as the yardstick holds the whole
# reference's: cms_offline --stage_steps=1 --end_hold=10; with --two_starts also from the online run
# over it, cms_offline --online_start) becomes the working trajectory of the first plan (cms_online
# --warm_start), which the default then converges as always, and the run is repeated so; then the gaps
# of the runs in RUNS_DIR and of the new ones against the same optima of YARDSTICK_DIR
# (scripts/gap_against_optima.py: a line per model, the gaps in OUT_DIR/{base,preview}.csv).
# Usage: bash experiments/gap_preview_start.sh RUNS_DIR YARDSTICK_DIR OUT_DIR [--two_starts]
#   e.g. after bash experiments/gap_first_plan.sh G fresh12:
#   bash experiments/gap_preview_start.sh G/runs_converged_fresh12 G/yardsticks out/preview_fresh12
# Needs a build (bash scripts/setup.sh); two runs at a time (the two cores). The gaps do not depend on
# the load (cms_online runs both plans as on one thread: each step waits for the second plan).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 3 ]; then
  echo "usage: bash experiments/gap_preview_start.sh RUNS_DIR YARDSTICK_DIR OUT_DIR [--two_starts]" >&2
  exit 2
fi
runs=$1 yardsticks=$2 out=$3
offline_flags=()
[ "${4:-}" = "--two_starts" ] && offline_flags=(--online_start)
bin=${CMS_BUILD_DIR:-build}/bin
shopt -s nullglob
files=("$runs"/default_*.h5)
[ ${#files[@]} -gt 0 ] || { echo "gap_preview_start.sh: no default_*.h5 in $runs" >&2; exit 2; }
mkdir -p "$out/work" "$out/runs_base" "$out/runs_preview"
one() {
  local run=$1 name plant rest model ref w lower
  name=$(basename "$run" .h5)
  name=${name#default_}
  plant=${name##*_} rest=${name%_*}
  model=${rest##*_} ref=${rest%_*}
  lower=$(echo "$model" | tr '[:upper:]' '[:lower:]')
  w=$out/work/${ref}_$model
  ln -sf "$(realpath "$run")" "$out/runs_base/"
  /usr/bin/python3 scripts/preview_start.py reference "$run" "${w}_reference.h5" "${w}_preview.h5"
  # cms_offline exits 1 when Ipopt did not converge (the file is still written: used as it is, and
  # said so), 2 on bad input (no file: this maneuver fails).
  local rc=0
  "$bin/cms_offline" --reference="${w}_preview.h5" --out="${w}_preview_optimum.h5" --model="$lower" \
    --stage_steps=1 --end_hold=10 --quiet "${offline_flags[@]}" > "${w}_offline.log" 2>&1 || rc=$?
  if [ "$rc" -eq 1 ]; then
    echo "gap_preview_start.sh: ${ref} ${model}: the preview's optimum did not converge (${w}_offline.log); used as it is" >&2
  elif [ "$rc" -ne 0 ]; then
    echo "gap_preview_start.sh: ${ref} ${model}: cms_offline failed with exit $rc (${w}_offline.log)" >&2
    return 1
  fi
  /usr/bin/python3 scripts/preview_start.py warm_start "${w}_preview_optimum.h5" "${w}_reference.h5" "${w}_warm_start.h5"
  "$bin/cms_online" --reference="${w}_reference.h5" --model="$lower" \
    --plant="$(echo "$plant" | tr '[:upper:]' '[:lower:]')" --warm_start="${w}_warm_start.h5" \
    --out="$out/runs_preview/default_${ref}_${model}_$plant.h5" > "${w}_online.log" 2>&1
}
pids=()
for run in "${files[@]}"; do
  one "$run" &
  pids+=($!)
  if [ ${#pids[@]} -ge 2 ]; then wait "${pids[0]}"; pids=("${pids[@]:1}"); fi
done
for pid in "${pids[@]}"; do wait "$pid"; done
for start in base preview; do
  /usr/bin/python3 scripts/gap_against_optima.py "$out/runs_$start" "$yardsticks" "$out/$start.csv"
done
