#!/usr/bin/env bash
# Reproduces the paper's Table V in simulation and the RTI timing; writes docs/results.md, every closed-loop
# run into out/table5_runs and their figures (the battery grid, Table V beside the paper's values) into
# out/table5_report. Extra arguments go to cms_table5 (e.g. --plant_config=FILE, --quick).
# Usage: bash experiments/reproduce_table5.sh   (run it on a quiet machine: it also measures speed)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bin=${CMS_BUILD_DIR:-build}/bin
mkdir -p out/table5_runs
# The default controller, with the paper's setup (--preset=paper) beside it; the table replaces the part
# of docs/results.md between its markers.
"$bin/cms_table5" --out=docs/results.md --beside=paper --runs_dir=out/table5_runs "$@"
# Debian's interpreter, which has python3-h5py and python3-matplotlib (a pyenv python3 may not).
/usr/bin/python3 scripts/cms_report.py --out=out/table5_report --title="Table V in simulation" out/table5_runs
echo "figures: out/table5_report/index.html"
