#!/usr/bin/env bash
# The offline optimum of many recordings (docs/batch.md): cms_offline on every recording (*.h5, *.csv) of
# IN_DIR, or of a list file, with GNU parallel, each to OUT_DIR/NAME.h5 with its log in
# OUT_DIR/logs/NAME.log; a summary table (recording, status, iterations, objective, wall time) ends it.
#   bash scripts/batch_offline.sh [-j N | --jobs=N] IN_DIR|LIST_FILE OUT_DIR [cms_offline flags...]
# -j: concurrent solves (default $BATCH_JOBS, else the number of cores); one Ipopt solve is serial.
# cms_offline: $CMS_OFFLINE, else build/bin/cms_offline of this repository, else the one on the PATH.
# A rerun skips the recordings already solved and runs the others again (failed, interrupted, new ones);
# a failure does not stop the rest. OUT_DIR/recordings.txt lists the recordings in index order (the list
# scripts/batch_offline.sbatch takes).
# Exit codes: 0 every recording solved, 1 some failed (listed after the table), 2 bad arguments.
set -uo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# shellcheck source=batch_list.sh
source "$here/batch_list.sh"

usage="usage: batch_offline.sh [-j N | --jobs=N] IN_DIR|LIST_FILE OUT_DIR [cms_offline flags...]"
bad() {
  echo "batch_offline.sh: $*" >&2
  exit 2
}

jobs=${BATCH_JOBS:-}
while [ $# -gt 0 ]; do
  case $1 in
    -h | --help) sed -n '2,11p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -j) [ $# -ge 2 ] || bad "-j needs a number"; jobs=$2; shift 2 ;;
    -j*) jobs=${1#-j}; shift ;;
    --jobs=*) jobs=${1#--jobs=}; shift ;;
    --) shift; break ;;
    -*) bad "unknown option $1 (cms_offline flags go after OUT_DIR; $usage)" ;;
    *) break ;;
  esac
done
[ $# -ge 2 ] || bad "$usage"
source_arg=$1
out=$2
shift 2
flags=("$@")
[ -n "$jobs" ] || jobs=$(nproc)
case $jobs in '' | *[!0-9]* | 0) bad "-j: '$jobs' is not a positive integer" ;; esac
for f in "${flags[@]}"; do
  case $f in
    --reference=* | --reference | -reference=* | --out=* | --out | -out=*)
      bad "$f: the batch sets --reference and --out itself" ;;
    -*) ;;
    *) bad "unexpected argument '$f' (cms_offline flags are --name=value)" ;;
  esac
done
[ -e "$source_arg" ] || bad "$source_arg: no such directory or list file"
command -v parallel >/dev/null 2>&1 || bad "GNU parallel is missing (apt-get install parallel; scripts/setup.sh)"
offline=$(batch_find_offline) || exit 2
export CMS_OFFLINE=$offline
mkdir -p "$out/logs" 2>/dev/null || bad "$out: cannot create the output directory"
out=$(cd "$out" && pwd)

entries=$(batch_entries "$source_arg") || exit 2
[ -n "$entries" ] || bad "$source_arg: no recordings (*.h5, *.csv)"
duplicates=$(while IFS= read -r r; do batch_name "$r"; done <<<"$entries" | LC_ALL=C sort | uniq -d)
[ -z "$duplicates" ] || bad "recordings with the same name (one output each): $(echo $duplicates)"
list="$out/recordings.txt"
printf '%s\n' "$entries" >"$list.tmp.$$" && mv -f "$list.tmp.$$" "$list" || bad "$out: cannot write $list"

todo="$out/logs/todo.$$"
total=0 skipped=0
: >"$todo"
while IFS= read -r r; do
  total=$((total + 1))
  if batch_is_done "$out" "$(batch_name "$r")"; then skipped=$((skipped + 1)); else printf '%s\n' "$r" >>"$todo"; fi
done <<<"$entries"
export BATCH_RUN_ID="$(date +%Y%m%dT%H%M%S).$$"
echo "batch_offline: $total recordings, $skipped solved before (skipped), $((total - skipped)) to run with" \
  "$jobs jobs; $offline ${flags[*]}"

start=$(date +%s)
interrupted=0
if [ -s "$todo" ]; then
  # -q keeps every argument one word; the status of each job is read from its status file, not from here.
  # In the background, so that a signal to this script reaches parallel, which stops its jobs (the next
  # run does them again).
  parallel -q -j "$jobs" --joblog "$out/logs/parallel.joblog" \
    bash "$here/batch_job.sh" {} "$out" "${flags[@]}" :::: "$todo" &
  parallel_pid=$!
  trap 'interrupted=1; kill -TERM "$parallel_pid" 2>/dev/null' INT TERM HUP
  while kill -0 "$parallel_pid" 2>/dev/null; do wait "$parallel_pid"; done
  trap - INT TERM HUP
fi
rm -f "$todo"
if [ "$interrupted" = 1 ]; then
  echo "batch_offline: interrupted after $(($(date +%s) - start)) s; run it again to resume"
else
  echo "batch_offline: done in $(($(date +%s) - start)) s"
fi
echo
batch_summary "$list" "$out"
code=$?
[ "$interrupted" = 1 ] && exit 1
exit "$code"
