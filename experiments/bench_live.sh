#!/usr/bin/env bash
# Speed of the live runtime: cms_live (AM by default) against cms_robot_sim --plant=vibration on loopback
# for --duration seconds of robot time (default 600 s, the bundled city drive repeated with crossfades),
# once without and once with --realtime. Prints, per run, the answer latency (datagram arrived to answer
# sent) p50, p99 and max, the preparation and feedback p99, the robot's late answers (and their share of
# all cycles) and the log's lost records, from the two processes' HDF5 logs.
#   bash experiments/bench_live.sh [DURATION_S] [MODEL] [PRESET]   (build first: bash scripts/setup.sh;
#   PRESET: cms_live's --preset, default)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${CMS_BUILD_DIR:-build}/bin
out=${CMS_OUT_DIR:-out}/bench_live
duration=${1:-600}
model=${2:-am}
preset=${3:-default}
port=${CMS_ROBOT_PORT:-49160}
mkdir -p "$out"
"$bin/make_long_reference" --duration="$duration" --out="$out/reference.h5" > /dev/null
echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores," \
     "load $(cut -d' ' -f1-3 /proc/loadavg); --preset=$preset"
for mode in plain realtime; do
  flags=""
  [ "$mode" = realtime ] && flags="--realtime"
  "$bin/cms_live" --robot_port="$port" --reference="$out/reference.h5" --model="$model" --preset="$preset" \
    --log="$out/live_$mode.h5" --progress=false --connect_timeout=30 $flags > "$out/live_$mode.txt" 2>&1 &
  live=$!
  sleep 0.5
  "$bin/cms_robot_sim" --controller_port="$port" --plant=vibration --duration=$((duration + 30)) \
    --max_late=10 --log="$out/robot_$mode.h5" > "$out/robot_$mode.txt" 2>&1 || true
  wait $live || true
  /usr/bin/python3 - "$out/live_$mode.h5" "$out/robot_$mode.h5" "$mode" "$out/live_$mode.txt" <<'PY'
import sys, h5py, numpy as np
live, robot, mode, text = sys.argv[1:5]
with h5py.File(live, "r") as f:
    idx = f["live/reference_index"][:]
    cue = idx >= 0
    lat = f["live/latency_answer"][:][cue] * 1e3
    prep = f["timing/preparation"][:][cue] * 1e3
    feed = f["timing/feedback"][:][cue] * 1e3
    lost = f["live"].attrs["records_lost"]
    status = f.attrs["status"]
with h5py.File(robot, "r") as r:
    late = r["robot/late"][:]
    ipoc = r["robot/ipoc"][:]
# The robot's late answers while the controller cued (after it stops, the robot counts the silence).
with h5py.File(live, "r") as f:
    live_ipoc = f["live/ipoc"][:][cue]
in_cueing = (ipoc >= live_ipoc.min()) & (ipoc <= live_ipoc.max())
n_late = int(late[in_cueing].sum())
realtime = [l for l in open(text) if "realtime:" in l]
print(f"{mode}: {cue.sum()} cueing cycles, status {status}"
      + (f"; {realtime[0].split('realtime:')[1].strip()}" if realtime else ""))
print(f"  answer latency ms: p50 {np.percentile(lat, 50):.3f}  p99 {np.percentile(lat, 99):.3f}  max {lat.max():.3f}")
print(f"  preparation p99 {np.percentile(prep, 99):.3f} ms, feedback p99 {np.percentile(feed, 99):.3f} ms")
print(f"  late answers {n_late} ({100.0 * n_late / in_cueing.sum():.3f} %), log records lost {int(lost)}")
PY
done
