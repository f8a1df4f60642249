#!/usr/bin/env bash
# Speed and memory of the offline optimizer (issue 4): wall time, Ipopt iterations and peak resident
# memory of cms_offline on the bundled 60 s real recording and on a 332 s one (the bundled recording
# repeated, the length of the paper's car drive), for SM and AM.
#   bash experiments/bench_offline.sh            # builds into build-offline/ (or $CMS_BUILD_DIR)
# Needs GNU time (/usr/bin/time, Debian package `time`) for the peak memory.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${CMS_BUILD_DIR:-build-offline}
if [ ! -x /usr/bin/time ]; then
  echo "bench_offline: /usr/bin/time missing (apt-get install time)" >&2
  exit 2
fi
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build_dir" --target cms_offline make_long_reference -j2 >/dev/null
bin="$build_dir/bin"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$bin/make_long_reference" --duration=59.988 --out="$work/ref60.h5" >/dev/null
"$bin/make_long_reference" --duration=332 --out="$work/ref332.h5" >/dev/null

echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg) at start"
printf '%-10s %-5s %8s %6s %10s %12s %10s  %s\n' reference model stages iter "wall [s]" "peak [MB]" objective status
for ref in 60 332; do
  for model in sm am; do
    log="$work/log_${ref}_${model}.txt"
    set +e
    /usr/bin/time -v "$bin/cms_offline" --reference="$work/ref$ref.h5" --out="$work/sol_${ref}_${model}.h5" \
      --model=$model --quiet "$@" >"$log" 2>&1
    rc=$?
    set -e
    wall=$(sed -n 's/.*Elapsed (wall clock) time (h:mm:ss or m:ss): //p' "$log" |
           awk -F: '{ if (NF == 3) print $1 * 3600 + $2 * 60 + $3; else print $1 * 60 + $2 }')
    peak_kb=$(sed -n 's/.*Maximum resident set size (kbytes): //p' "$log")
    summary=$(grep '^status ' "$log" || echo "status ? (exit $rc)")
    iter=$(echo "$summary" | sed -n 's/.*), \([0-9]*\) iterations.*/\1/p')
    objective=$(echo "$summary" | sed -n 's/.*objective \([^,]*\),.*/\1/p')
    stages=$(echo "$summary" | sed -n 's/.* \([0-9]*\) stages.*/\1/p')
    status=$(echo "$summary" | awk '{print $2}')
    printf '%-10s %-5s %8s %6s %10.2f %12.0f %10s  %s\n' "${ref} s" "$model" "$stages" "$iter" "$wall" \
      "$((peak_kb / 1024))" "$objective" "$status (exit $rc)"
  done
done
