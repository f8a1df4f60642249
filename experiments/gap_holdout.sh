#!/usr/bin/env bash
# The default controller on maneuvers that no test and no lever of the gap study uses (docs/gap.md,
# "Maneuvers not in the tests"): the battery's other 44 signals and the double lane change at 40, 50,
# 70, 90 and 100 km/h, each against the better of two 12 ms optima (--yardstick_restart), then a
# markdown table of the gaps (scripts/gap_table.py).
# Usage: bash experiments/gap_holdout.sh [OUT_DIR] [cms_gap_study flags, e.g. --pairs=sm:ideal]
# Needs a build (bash scripts/setup.sh). The 12 ms optima are solved once and kept in OUT_DIR/yardsticks.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/gap_holdout}
shift || true
bin=build/bin
mkdir -p "$out/refs"
[ -d "$out/refs/battery" ] || "$bin/cms_signal" --battery --out_dir="$out/refs/battery" > /dev/null
references=""
for f in "$out"/refs/battery/*.h5; do
  case "$(basename "$f" .h5)" in
    f_x_pulse_A4_D3 | f_x_doublet_A4_D1 | f_y_pulse_A4_D3 | f_y_doublet_A4_D1) ;;  # in the study
    *) references="$references$f," ;;
  esac
done
references="${references}dlc:40,dlc:50,dlc:70,dlc:90,dlc:100"
"$bin/cms_gap_study" --references="$references" --variants=default --yardstick_restart --yardstick_dir="$out/yardsticks" \
  --out="$out/holdout.csv" "$@"
/usr/bin/python3 scripts/gap_table.py "$out/holdout.csv" > "$out/holdout.md"
echo "wrote $out/holdout.csv and $out/holdout.md"
