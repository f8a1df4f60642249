#!/usr/bin/env bash
# The main job: sets up and builds (scripts/setup.sh), then on the bundled real recording (a 60 s
# city drive) evaluates the model at the neutral state, computes the offline optimum (Ipopt), runs
# the online RTI controller in closed loop against the vibrating plant, and compares the two.
# Outputs go to out/ (or $CMS_OUT_DIR).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bin=${CMS_BUILD_DIR:-build}/bin
out=${CMS_OUT_DIR:-out}
mkdir -p "$out"

echo "== inertial output at the neutral state: f_x f_y f_z omega_x omega_y omega_z"
"$bin/cms_model"

echo "== reference: the bundled recording, imported to the head frame at 12 ms"
"$bin/cms_signal" --bundled --out="$out/city.h5"

echo "== offline optimum (SM, whole recording)"
"$bin/cms_offline" --reference="$out/city.h5" --out="$out/city_offline.h5" --model=sm

echo "== online RTI controller (AM), closed loop against the vibrating plant"
"$bin/cms_online" --reference="$out/city.h5" --out="$out/city_online.h5" --model=am --plant=vibration --progress=false

echo "== online against offline"
"$bin/cms_compare" --run="$out/city_online.h5" --offline="$out/city_offline.h5"
