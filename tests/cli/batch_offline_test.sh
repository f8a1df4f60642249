#!/usr/bin/env bash
# scripts/batch_offline.sh (docs/batch.md) on three short recordings, one of them a corrupt .h5: two
# outputs, the failure reported, the summary table, exit 1; a rerun skips the two solved ones; a run
# stopped mid-way (SIGTERM to the script, then SIGKILL to everything) resumes; the index-to-file mapping
# of scripts/batch_list.sh; bad arguments exit 2. Run by ctest from the source directory with CMS_BIN_DIR.
set -uo pipefail
bin=${CMS_BIN_DIR:?CMS_BIN_DIR must name the bin/ directory of the build}
repo=$(pwd)
batch="$repo/scripts/batch_offline.sh"
list_tool="$repo/scripts/batch_list.sh"
export CMS_OFFLINE="$bin/cms_offline"
tmp=$(mktemp -d "${TMPDIR:-/tmp}/cms_batch_test.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
failures=0
check() {  # check DESCRIPTION COMMAND...
  local what=$1
  shift
  if "$@"; then echo "ok: $what"; else echo "FAIL: $what"; failures=$((failures + 1)); fi
}
contains() { grep -qF -- "$2" "$1"; }
signal() {  # signal OUT CHANNEL DURATION
  "$bin/cms_signal" --shape=doublet --channel="$2" --amplitude=2 --duration="$3" --lead_in=0.5 --tail=0.5 \
    --out="$1" >/dev/null || { echo "cms_signal failed for $1"; exit 1; }
}

# ---- three recordings, one broken: two outputs, one failure, the table, exit 1.
mkdir -p "$tmp/in"
signal "$tmp/in/a_fy.h5" f_y 1
signal "$tmp/in/b_fx.csv" f_x 1
head -c 3000 /dev/urandom >"$tmp/in/c_broken.h5"
bash "$batch" -j2 "$tmp/in" "$tmp/out" --tol=1e-6 >"$tmp/run1.txt" 2>&1
code=$?
cat "$tmp/run1.txt"
check "first run exits 1 (one failed)" [ "$code" = 1 ]
check "a_fy.h5 written" [ -f "$tmp/out/a_fy.h5" ]
check "b_fx.h5 written (from a CSV recording)" [ -f "$tmp/out/b_fx.h5" ]
check "no output for the broken recording" [ ! -e "$tmp/out/c_broken.h5" ]
check "summary header" contains "$tmp/run1.txt" "| recording | status | iterations | objective | wall time [s] |"
check "a_fy row with iterations, objective and wall time" \
  grep -Eq '^\| a_fy \| solved \| [0-9]+ \| [-+0-9.e]+ \| [0-9]+\.[0-9] \|$' "$tmp/run1.txt"
check "b_fx row" grep -Eq '^\| b_fx \| solved \| [0-9]+ \| ' "$tmp/run1.txt"
check "c_broken row" contains "$tmp/run1.txt" "| c_broken | bad input (exit 2) |"
check "2 of 3 solved" contains "$tmp/run1.txt" "2 of 3 recordings solved"
check "the failure names the broken file" grep -q "^  c_broken: cms_offline: .*c_broken.h5" "$tmp/run1.txt"
check "logs written" [ -s "$tmp/out/logs/a_fy.log" ] && [ -s "$tmp/out/logs/c_broken.log" ]
check "iterations in the table are the solution's" \
  grep -Eq "^\| a_fy \| solved \| $(sed -n 's/.*, \([0-9]*\) iterations, .*/\1/p' "$tmp/out/logs/a_fy.log") \|" "$tmp/run1.txt"
stamp_a=$(stat -c %Y.%N "$tmp/out/a_fy.h5")

# ---- the rerun skips the two solved ones and runs the broken one again.
bash "$batch" "$tmp/in" "$tmp/out" --tol=1e-6 >"$tmp/run2.txt" 2>&1
code=$?
cat "$tmp/run2.txt"
check "rerun exits 1 (the broken one fails again)" [ "$code" = 1 ]
check "rerun skips two" contains "$tmp/run2.txt" "3 recordings, 2 solved before (skipped), 1 to run"
check "skipped rows say so" contains "$tmp/run2.txt" "| a_fy | solved (earlier run) |"
check "a_fy.h5 untouched" [ "$(stat -c %Y.%N "$tmp/out/a_fy.h5")" = "$stamp_a" ]
rm "$tmp/in/c_broken.h5"
bash "$batch" "$tmp/in" "$tmp/out" >"$tmp/run3.txt" 2>&1
code=$?
check "without the broken one: exit 0, nothing to run" [ "$code" = 0 ] && contains "$tmp/run3.txt" "0 to run" &&
  contains "$tmp/run3.txt" "2 of 2 recordings solved"

# ---- an interrupted run resumes: a list file (relative paths, a comment), one job at a time.
mkdir -p "$tmp/in2"
for name in p_fx:f_x q_fy:f_y r_fz:f_z; do
  signal "$tmp/in2/${name%%:*}.h5" "${name#*:}" 3
done
printf '# three recordings\np_fx.h5\n\nq_fy.h5\n  r_fz.h5  \n' >"$tmp/in2/list.txt"
mapping_ok=1
for i in 0 1 2; do
  [ "$(bash "$list_tool" pick "$tmp/in2/list.txt" "$i")" = "$(bash "$list_tool" entries "$tmp/in2/list.txt" |
    sed -n "$((i + 1))p")" ] || mapping_ok=0
done
check "pick i is line i+1 of entries" [ "$mapping_ok" = 1 ]
check "entries resolve relative to the list file" \
  [ "$(bash "$list_tool" entries "$tmp/in2/list.txt" | head -n 1)" = "$tmp/in2/p_fx.h5" ]
check "count" [ "$(bash "$list_tool" count "$tmp/in2/list.txt")" = 3 ]
bash "$list_tool" pick "$tmp/in2/list.txt" 3 2>/dev/null
check "pick out of range exits 2" [ $? = 2 ]

# Waits (bounded) until the first recording is solved and the second has started, then stops the run.
wait_for_second() {
  local i
  for i in $(seq 1 1200); do
    if [ -f "$tmp/out2/logs/p_fx.status" ] && [ -f "$tmp/out2/logs/q_fy.log" ] && [ ! -f "$tmp/out2/logs/q_fy.status" ]; then
      return 0
    fi
    sleep 0.05
  done
  return 1
}
rm -rf "$tmp/out2"
setsid bash "$batch" -j1 "$tmp/in2/list.txt" "$tmp/out2" >"$tmp/run4.txt" 2>&1 &
pid=$!
check "the run reached its second recording" wait_for_second
kill -TERM "$pid"
wait "$pid"
code=$?
cat "$tmp/run4.txt"
check "SIGTERM: exit 1 and says interrupted" [ "$code" = 1 ] && contains "$tmp/run4.txt" "interrupted"
check "SIGTERM: q_fy is not counted as done" [ ! -f "$tmp/out2/logs/q_fy.status" ]
check "SIGTERM: its row says not run" contains "$tmp/run4.txt" "| q_fy | not run |"
none_running() { ! pgrep -f -- "[-]-out=$tmp/out2/" >/dev/null; }  # [-]: the pattern does not match itself
check "SIGTERM: no cms_offline left running" none_running
# Resume, and kill everything (SIGKILL to the process group) in the middle of the second recording.
rm -f "$tmp/out2/logs/q_fy.log"
setsid bash "$batch" -j1 "$tmp/in2/list.txt" "$tmp/out2" >"$tmp/run5.txt" 2>&1 &
pid=$!
check "the resumed run reached its second recording" wait_for_second
# Every process of the run's session: the script, parallel, and the jobs (in process groups of their own).
kill -KILL $(ps -o pid= -s "$pid") 2>/dev/null
wait "$pid" 2>/dev/null
sleep 0.2
check "SIGKILL: q_fy is not counted as done" [ ! -f "$tmp/out2/logs/q_fy.status" ]
bash "$batch" -j2 "$tmp/in2/list.txt" "$tmp/out2" >"$tmp/run6.txt" 2>&1
code=$?
cat "$tmp/run6.txt"
check "resumed: exit 0" [ "$code" = 0 ]
check "resumed: p_fx skipped, two run" contains "$tmp/run6.txt" "3 recordings, 1 solved before (skipped), 2 to run"
check "resumed: all three solved" contains "$tmp/run6.txt" "3 of 3 recordings solved"
check "resumed: no temporary files left" [ -z "$(find "$tmp/out2" -name '*.tmp.*')" ]
check "resumed: the outputs are whole Trajectory files" /usr/bin/python3 -c "
import h5py, sys
for name in ('p_fx', 'q_fy', 'r_fz'):
    with h5py.File('$tmp/out2/' + name + '.h5', 'r') as f:
        assert f['q'].shape[1] == 8 and f.attrs['status'] in (b'solved', 'solved'), name
"

# ---- bad arguments exit 2.
bash "$batch" "$tmp/nonexistent" "$tmp/out3" >/dev/null 2>&1
check "missing input: exit 2" [ $? = 2 ]
bash "$batch" -j0 "$tmp/in" "$tmp/out3" >/dev/null 2>&1
check "-j0: exit 2" [ $? = 2 ]
bash "$batch" "$tmp/in" "$tmp/out3" --out=x.h5 >/dev/null 2>&1
check "--out among the flags: exit 2" [ $? = 2 ]
mkdir -p "$tmp/empty"
bash "$batch" "$tmp/empty" "$tmp/out3" >/dev/null 2>&1
check "no recordings: exit 2" [ $? = 2 ]
bash "$batch" "$tmp/in" >/dev/null 2>&1
check "no OUT_DIR: exit 2" [ $? = 2 ]

if [ "$failures" -gt 0 ]; then
  echo "$failures checks failed"
  exit 1
fi
echo "all checks passed"
