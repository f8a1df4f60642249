#!/usr/bin/env bash
# Sets up (scripts/setup.sh) and runs the whole test suite with ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
ctest --test-dir "${CMS_BUILD_DIR:-build}" --output-on-failure -j"$(nproc)" --timeout 300
