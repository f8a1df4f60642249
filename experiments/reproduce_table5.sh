#!/usr/bin/env bash
# Reproduces the paper's Table V in simulation and the RTI timing; writes docs/results.md.
# Usage: bash experiments/reproduce_table5.sh   (run it on a quiet machine: it also measures speed)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
build/bin/cms_table5 --out=docs/results.md
