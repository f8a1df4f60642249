#!/usr/bin/env bash
# The main job: sets up and builds (scripts/setup.sh), then on the bundled real recording (a 60 s
# city drive) evaluates the model at the neutral state, computes the offline optimum on the 12 ms grid
# (Ipopt; the best achievable motion) and runs the online RTI controller in closed loop against the
# vibrating plant, each with the plain (SM) and the augmented (AM) model, compares like with like (SM
# online with SM offline, AM with AM) and draws the figures of all four runs (scripts/cms_report.py).
# Outputs go to out/ (or $CMS_OUT_DIR); the last line names the index page of the figures.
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

# The best achievable motion: the optimum on the controller's own 12 ms grid (--stage_steps=1). The
# default 48 ms stages (--stage_steps=4) solve four to six times faster but are not a bound for a
# controller that commands every 12 ms (docs/gap.md).
for model in sm am; do
  echo "== offline optimum (${model^^}, whole recording, 12 ms stages: the best achievable motion)"
  "$bin/cms_offline" --reference="$out/city.h5" --out="$out/city_offline_$model.h5" --model=$model \
    --stage_steps=1 --end_hold=10 --quiet
done

for model in sm am; do
  echo "== online RTI controller (${model^^}), closed loop against the vibrating plant"
  "$bin/cms_online" --reference="$out/city.h5" --out="$out/city_online_$model.h5" --model=$model \
    --plant=vibration --progress=false
done

for model in sm am; do
  echo "== online against offline, both ${model^^}"
  "$bin/cms_compare" --run="$out/city_online_$model.h5" --offline="$out/city_offline_$model.h5"
done

echo "== figures"
# Debian's interpreter, which has python3-h5py and python3-matplotlib (a pyenv python3 may not).
/usr/bin/python3 scripts/cms_report.py --out="$out/report" --title="Bundled city drive: offline and online, SM and AM" \
  "$out/city.h5" "$out/city_offline_sm.h5" "$out/city_online_sm.h5" "$out/city_offline_am.h5" \
  "$out/city_online_am.h5"
echo "figures: $out/report/index.html"
