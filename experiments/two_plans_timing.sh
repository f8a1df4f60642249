#!/usr/bin/env bash
# Step times of two plans and one plan (docs/online.md, "Two plans"), on the bundled drive and the lane
# change at 60 km/h (where the wrist turns, so both plans run): the default (two plans) as the live
# runtime runs it (the second plan on a worker thread, a cycle every 12 ms on the steady clock,
# cms_gap_study --live_timing), the same on one thread, the default started at the checks without
# waiting for a distinct mirror
# (alternative_plan.wait_for_distinct_mirror = 0) as live, --preset=one_plan48 (one plan, 4.8 s) and
# --preset=one_plan; AM on the vibrating plant and SM on the ideal one, one run at a time; then a
# markdown table of step p50 / p99 / max, feedback p99, the gap, the late second plans, the cycles that
# waited for a distinct mirror, the second plan's starts and the mean interior-point iterations per step
# of the plan's and the second controller's QPs. Step times depend on the machine's load:
# run it on an otherwise idle machine with 2 cores or more.
# Usage: bash experiments/two_plans_timing.sh [OUT_DIR]
# Needs a build (bash scripts/setup.sh); the 12 ms optima are solved once and kept in OUT_DIR/yardsticks.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/two_plans_timing}
bin=${CMS_BUILD_DIR:-build}/bin
mkdir -p "$out/refs"
[ -f "$out/refs/city60.h5" ] || "$bin/cms_signal" --bundled --out="$out/refs/city60.h5" > /dev/null
# name|preset|keys over the preset|cms_gap_study flags (it runs two plans on one thread unless the keys
# say otherwise)
setups=("default|default|alternative_plan.parallel = 1|--live_timing"
        "default_one_thread|default||"
        "default_at_checks|default|alternative_plan.parallel = 1;alternative_plan.wait_for_distinct_mirror = 0|--live_timing"
        "one_plan48|one_plan48||"
        "one_plan|one_plan||")
names=()
for setup in "${setups[@]}"; do
  IFS='|' read -r name preset keys flags <<< "$setup"
  names+=("$name")
  rm -rf "$out/runs_$name"
  if [ -z "$keys" ]; then variant=(--variants="$preset"); else variant=(--variants= --custom_preset="$preset" --custom="$keys"); fi
  # shellcheck disable=SC2086
  "$bin/cms_gap_study" --references="$out/refs/city60.h5,dlc:60" "${variant[@]}" $flags \
    --pairs=am:vibration,sm:ideal --yardstick_dir="$out/yardsticks" --runs_dir="$out/runs_$name" \
    --out="$out/$name.csv" --progress=false > "$out/$name.log"
done
/usr/bin/python3 - "$out" "${names[@]}" > "$out/steps.md" <<'PY'
import csv, glob, sys
import h5py
out, names = sys.argv[1], sys.argv[2:]
print("| setup | reference | model | step p50 / p99 / max [ms] | feedback p99 [ms] | gap | second plan late | waiting | starts | QP iterations: plan / second |")
print("|---|---|---|---|---|---|---|---|---|---|")
for name in names:
    for row in csv.DictReader(open(f"{out}/{name}.csv")):
        run = glob.glob(f"{out}/runs_{name}/*_{row['reference']}_{row['model']}_{row['plant']}.h5")[0]
        attrs = h5py.File(run, "r").attrs
        late = f"{int(attrs['alternative_late'])} of {int(attrs['steps'])}" if "alternative_late" in attrs else ""
        waits = f"{int(attrs['alternative_waits'])}" if "alternative_waits" in attrs else ""
        starts = f"{int(attrs['alternative_restarts'])}" if "alternative_restarts" in attrs else ""
        iterations = f"{float(attrs['mean_qp_iterations']):.1f}"
        if "alternative_mean_qp_iterations" in attrs:
            iterations += f" / {float(attrs['alternative_mean_qp_iterations']):.1f}"
        print(f"| {name} | {row['reference']} | {row['model']} {row['plant']} | {float(row['step_p50_ms']):.2f} / "
              f"{float(row['step_p99_ms']):.2f} / {float(row['step_max_ms']):.2f} | "
              f"{float(row['feedback_p99_ms']):.3f} | {float(row['gap']):.3f} | {late} | {waits} | {starts} | {iterations} |")
PY
echo "wrote $out/steps.md"
