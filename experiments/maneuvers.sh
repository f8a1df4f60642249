# shellcheck shell=bash
# The maneuver sets of docs/gap.md, for the experiment scripts to source (not to run):
#   battery55_references OUT_DIR BIN   the paper's 48 test signals (cms_signal --battery, built into
#                                      OUT_DIR/refs/battery once) and the double lane change at 40-100 km/h
#                                      ("The horizon on 55 maneuvers")
#   fresh12_references OUT_DIR BIN     the 12 maneuvers that no choice was made on: amplitudes and
#                                      durations between the battery's (built into OUT_DIR/refs/fresh
#                                      once) and the lane change at 45, 65 and 85 km/h ("Two plans")
#   second16_references OUT_DIR BIN    16 more that no choice was made on: amplitudes between the
#                                      battery's, durations of 1.5 and 2.5 s (built into OUT_DIR/refs/second
#                                      once) and the lane change at 55, 75 and 95 km/h ("A second set of
#                                      maneuvers not in the tests")
#   lowspeed4_references OUT_DIR BIN   the double lane change at 30, 35, 42 and 48 km/h ("Lane changes at
#                                      30-48 km/h"; built in memory, nothing written)
# Each prints the comma-separated --references of cms_gap_study.

battery55_references() {
  local out=$1 bin=$2
  [ -d "$out/refs/battery" ] || "$bin/cms_signal" --battery --out_dir="$out/refs/battery" > /dev/null
  echo "$(ls "$out"/refs/battery/*.h5 | paste -sd,),dlc:40,dlc:50,dlc:60,dlc:70,dlc:80,dlc:90,dlc:100"
}

# synthetic_references DIR BIN CHANNEL:SHAPE:AMPLITUDE:DURATION...: builds each signal into DIR once
# (cms_signal) and prints the files, each followed by a comma.
synthetic_references() {
  local dir=$1 bin=$2 list="" f channel shape amplitude duration file
  shift 2
  mkdir -p "$dir"
  for f in "$@"; do
    IFS=: read -r channel shape amplitude duration <<< "$f"
    file="$dir/${channel}_${shape}_A${amplitude}_D${duration}.h5"
    [ -f "$file" ] || "$bin/cms_signal" --channel="$channel" --shape="$shape" --amplitude="$amplitude" \
      --duration="$duration" --out="$file" > /dev/null
    list="$list$file,"
  done
  echo "$list"
}

fresh12_references() {
  local list
  list=$(synthetic_references "$1/refs/fresh" "$2" f_y:doublet:3:2 f_y:pulse:3:2 f_x:doublet:3:2 f_x:pulse:3:2 \
    omega_z:triangle:0.75:2 omega_z:triangle_doublet:0.75:2 omega_x:triangle_doublet:0.2:2 omega_y:triangle:0.2:2 \
    f_z:doublet:1.5:2)
  echo "${list}dlc:45,dlc:65,dlc:85"
}

second16_references() {
  local list
  list=$(synthetic_references "$1/refs/second" "$2" f_x:doublet:2.5:1.5 f_x:pulse:3.5:2.5 f_y:doublet:3.5:2.5 \
    f_y:pulse:2.5:1.5 f_z:doublet:1.2:2.5 f_z:pulse:1.8:1.5 omega_x:triangle:0.25:1.5 \
    omega_x:triangle_doublet:0.25:2.5 omega_y:triangle:0.25:2.5 omega_y:triangle_doublet:0.2:1.5 \
    omega_z:triangle:0.6:2.5 omega_z:triangle_doublet:0.6:1.5 omega_z:triangle_doublet:0.9:2.5)
  echo "${list}dlc:55,dlc:75,dlc:95"
}

lowspeed4_references() {
  echo "dlc:30,dlc:35,dlc:42,dlc:48"
}
