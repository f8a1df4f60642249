#!/usr/bin/env bash
# The install and the CMake package (docs/install.md), end to end:
#   1. cmake --install the build into a fresh prefix; the programs, headers, data, configs and the
#      package files are there, test programs are not, and the exported targets carry no -march and
#      no path of the source or build tree;
#   2. a downstream project (tests/install/downstream/) configures against the prefix alone
#      (CMAKE_PREFIX_PATH), builds without this build's flags, and prints the model's output at the
#      neutral state and the bundled recording, which must match the installed cms_model and data;
#   3. the installed programs find the installed data (io/data_paths.h): with $CMS_DATA_DIR unset
#      and the installed recording cut to its first 10 s, the installed cms_signal --bundled and the
#      downstream program placed in the prefix's bin/ read the cut copy, not the source tree's data/;
#      $CMS_DATA_DIR wins over both; outside the prefix the source tree's data/ is used.
# Usage: install_test.sh BUILD_DIR SOURCE_DIR CMAKE_COMMAND CXX_COMPILER C_COMPILER
set -euo pipefail
build_dir=$1
source_dir=$2
cmake_command=$3
cxx_compiler=$4
c_compiler=$5

work=$(mktemp -d "${TMPDIR:-/tmp}/cms_install_test.XXXXXX")
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix
unset CMS_DATA_DIR

fail() {
  echo "FAIL: $*" >&2
  exit 1
}

# --- 1. The install.
"$cmake_command" --install "$build_dir" --prefix "$prefix" >"$work/install.log" ||
  { cat "$work/install.log"; fail "cmake --install"; }
for program in cms_model cms_signal cms_offline cms_online cms_compare cms_live cms_robot_sim \
               cms_vehicle_sim cms_identify cms_table5 cms_report; do
  [ -x "$prefix/bin/$program" ] || fail "bin/$program is not installed"
done
if ls "$prefix/bin" | grep -E '_tests?$'; then fail "test programs are installed"; fi
share=$prefix/share/cms_motion_cueing
[ -f "$share/data/comma2k19_city_60s_imu.csv" ] || fail "the bundled recording is not installed"
[ -f "$share/data/LICENSE.comma2k19" ] || fail "the data's licence is not installed"
[ -f "$share/configs/default.cfg" ] || fail "configs/default.cfg is not installed"
include=$prefix/include/cms_motion_cueing
for header in core/kinematics.h io/recording.h offline/offline_solver.h online/closed_loop.h \
              online/qp/riccati_ipm_solver.h online/live/live_runtime.h offline/identify/identification_log.h; do
  [ -f "$include/$header" ] || fail "header $header is not installed"
done
package_dir=$(dirname "$(find "$prefix" -name CmsMotionCueingConfig.cmake)")
[ -f "$package_dir/CmsMotionCueingTargets.cmake" ] || fail "CmsMotionCueingTargets.cmake is not installed"
[ -f "$package_dir/CmsMotionCueingConfigVersion.cmake" ] || fail "the package version file is not installed"
if grep -n -- '-march' "$package_dir"/*.cmake; then fail "the exported targets carry -march"; fi
if grep -n -e "$source_dir" -e "$build_dir" "$package_dir"/*.cmake; then
  fail "the exported targets name the source or build tree"
fi
echo "install: ok ($(ls "$prefix/bin" | wc -l) programs)"

# --- 2. The downstream project, against the prefix only.
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache); fi
"$cmake_command" -S "$source_dir/tests/install/downstream" -B "$work/downstream" \
  -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_CXX_COMPILER="$cxx_compiler" \
  -DCMAKE_C_COMPILER="$c_compiler" "${launcher[@]}" >"$work/configure.log" 2>&1 ||
  { cat "$work/configure.log"; fail "configuring the downstream project"; }
grep -q "CmsMotionCueing_DIR=$prefix/" "$work/configure.log" ||
  { grep CmsMotionCueing_DIR "$work/configure.log"; fail "the package was not found in the prefix"; }
"$cmake_command" --build "$work/downstream" -j2 >"$work/build.log" 2>&1 ||
  { cat "$work/build.log"; fail "building the downstream project"; }
if grep -n -- '-march' "$work/downstream/CMakeFiles/cms_downstream.dir/flags.make"; then
  fail "the downstream build got -march"
fi

"$work/downstream/cms_downstream_link_check" >"$work/link_check.out" || fail "cms_downstream_link_check"
grep -qx "offline_hessian hybrid" "$work/link_check.out" || fail "link check: $(cat "$work/link_check.out")"
grep -qx "online_model AM" "$work/link_check.out" || fail "link check: $(cat "$work/link_check.out")"

"$work/downstream/cms_downstream" >"$work/downstream.out" || fail "cms_downstream"
cat "$work/downstream.out"
value() { awk -v key="$1" '$1 == key { $1 = ""; print substr($0, 2) }' "$2"; }
[ "$(value q_neutral "$work/downstream.out")" = \
  "5.000000 1.571000 -1.096000 0.747000 0.000000 0.349000 0.000000 1.550000" ] ||
  fail "q_neutral read through the installed headers differs from the defaults (ABI mismatch?)"
# The neutral head frame is upright to ~5e-4 rad (docs/model.md): f_H = (0, 0, -9.81) within 1e-2.
read -r fx fy fz <<<"$(value specific_force "$work/downstream.out")"
awk -v x="$fx" -v y="$fy" -v z="$fz" 'BEGIN {
  exit !(x * x < 1e-4 && y * y < 1e-4 && (z + 9.81) * (z + 9.81) < 1e-4) }' ||
  fail "specific force at the neutral state is ($fx, $fy, $fz), expected (0, 0, -9.81)"
# The installed cms_model (at q_neutral, v = u = 0 by default) prints the same y on its first line.
"$prefix/bin/cms_model" >"$work/cms_model.out" || fail "installed cms_model"
read -r mx my mz _ <"$work/cms_model.out"
awk -v a="$mx $my $mz" -v b="$fx $fy $fz" 'BEGIN {
  split(a, p, " "); split(b, q, " ")
  for (i = 1; i <= 3; ++i) if ((p[i] - q[i]) * (p[i] - q[i]) > 1e-12) exit 1 }' ||
  fail "cms_model prints f_H = ($mx, $my, $mz), the downstream program ($fx, $fy, $fz)"
# Outside the prefix the downstream program reads the source tree's data/ (the build tree's rule).
[ "$(value data_dir "$work/downstream.out")" = "$source_dir/data" ] ||
  fail "downstream data_dir is '$(value data_dir "$work/downstream.out")', expected $source_dir/data"
[ "$(value recording_samples "$work/downstream.out")" = 5000 ] || fail "the bundled recording has not 5000 samples"
[ "$(value recording_mean_specific_force "$work/downstream.out")" = "0.57 -0.13 -9.66" ] ||
  fail "the bundled recording's mean specific force differs (docs/formats.md: 0.57, -0.13, -9.66)"
echo "downstream: ok"

# --- 3. Installed programs read the installed data.
recording=$share/data/comma2k19_city_60s_imu.csv
head -n 1045 "$recording" >"$work/cut.csv"  # header and the first 10.0 s (rows every ~9.6 ms)
cp "$work/cut.csv" "$recording"
cp "$work/downstream/cms_downstream" "$prefix/bin/"
mkdir "$work/elsewhere"
cd "$work/elsewhere"
"$prefix/bin/cms_signal" --bundled --out=city.h5 >"$work/signal.out" || fail "installed cms_signal --bundled"
cat "$work/signal.out"
samples=$(sed -n 's/.*: \([0-9]*\) samples.*/\1/p' "$work/signal.out")
[ -n "$samples" ] && [ "$samples" -lt 1000 ] ||
  fail "installed cms_signal --bundled did not read the installed (cut) recording: $(cat "$work/signal.out")"
"$prefix/bin/cms_downstream" >"$work/in_prefix.out" || fail "cms_downstream in the prefix"
[ "$(value data_dir "$work/in_prefix.out")" = "$prefix/bin/../share/cms_motion_cueing/data" ] ||
  fail "in the prefix, data_dir is '$(value data_dir "$work/in_prefix.out")'"
[ "$(value recording_samples "$work/in_prefix.out")" = "$samples" ] ||
  fail "in the prefix, the recording has $(value recording_samples "$work/in_prefix.out") samples, expected $samples"
mkdir "$work/env_data"
cp "$source_dir/data/comma2k19_city_60s_imu.csv" "$work/env_data/"
CMS_DATA_DIR=$work/env_data "$prefix/bin/cms_downstream" >"$work/env.out" || fail "cms_downstream with CMS_DATA_DIR"
[ "$(value data_dir "$work/env.out")" = "$work/env_data" ] || fail "CMS_DATA_DIR does not take precedence"
[ "$(value recording_samples "$work/env.out")" = 5000 ] || fail "CMS_DATA_DIR's recording not read"
# The installed example config is the defaults: cms_model gives the same output with it.
"$prefix/bin/cms_model" --config="$share/configs/default.cfg" >"$work/cms_model_config.out" || fail "installed cms_model --config=configs/default.cfg"
cmp -s "$work/cms_model.out" "$work/cms_model_config.out" || fail "configs/default.cfg changes cms_model's output"
echo "data paths: ok"
