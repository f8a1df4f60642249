#!/usr/bin/env bash
# The online controller's gap to the best achievable motion (docs/gap.md): builds the references, then
# runs cms_gap_study over the levers.
# Usage: bash experiments/gap_study.sh [OUT_DIR] [cms_gap_study flags, e.g. --variants=paper,default]
# Needs a build (bash scripts/setup.sh). The 12 ms optima are solved once and kept in OUT_DIR/yardsticks.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/gap_study}
shift || true
bin=build/bin
mkdir -p "$out/refs"
[ -f "$out/refs/city60.h5" ] || "$bin/cms_signal" --bundled --out="$out/refs/city60.h5" > /dev/null
[ -f "$out/refs/city332.h5" ] || "$bin/make_long_reference" --duration=332 --out="$out/refs/city332.h5" > /dev/null
[ -d "$out/refs/battery" ] || "$bin/cms_signal" --battery --out_dir="$out/refs/battery" > /dev/null
# The battery's strongest signals: the full amplitude A, both durations, on the two main channels.
battery=""
for name in f_x_pulse_A4_D3 f_x_doublet_A4_D1 f_y_pulse_A4_D3 f_y_doublet_A4_D1; do
  battery="$battery,$out/refs/battery/$name.h5"
done
# The double lane change of io/vehicle_maneuver.h at 80 and 60 km/h (built in memory as dlc:SPEED; the
# slower one needs the longer look-ahead, and no test uses it).
references="$out/refs/city60.h5,dlc:80,dlc:60${battery},$out/refs/city332.h5"
"$bin/cms_gap_study" --references="$references" --yardstick_dir="$out/yardsticks" --out="$out/study.csv" "$@"
echo "wrote $out/study.csv"
