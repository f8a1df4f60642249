#!/usr/bin/env bash
# One recording of a batch (docs/batch.md): cms_offline --reference=RECORDING --out=OUT_DIR/NAME.h5
# [flags], its output in OUT_DIR/logs/NAME.log, and OUT_DIR/logs/NAME.status once it has exited. A
# recording already solved (status exit=0 and its output present) is skipped. Run by
# scripts/batch_offline.sh (GNU parallel) and scripts/batch_offline.sbatch (Slurm).
#   batch_job.sh RECORDING OUT_DIR [cms_offline flags...]
# Exit code: cms_offline's (0 solved or skipped, 1 not converged, 2 bad input), 2 for bad arguments.
# cms_offline writes NAME.h5 atomically (a temporary file renamed when complete) and the status file is
# renamed into place after it, so a killed job leaves neither a half-written output nor a status that
# says it finished; its temporary file is removed by the next attempt.
set -uo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# shellcheck source=batch_list.sh
source "$here/batch_list.sh"

if [ $# -lt 2 ]; then
  echo "usage: batch_job.sh RECORDING OUT_DIR [cms_offline flags...]" >&2
  exit 2
fi
recording=$1
out=$2
shift 2
offline=$(batch_find_offline) || exit 2
name=$(batch_name "$recording")
mkdir -p "$out/logs" || exit 2
status="$out/logs/$name.status"
log="$out/logs/$name.log"

if batch_is_done "$out" "$name"; then
  echo "$name: solved before, skipped"
  exit 0
fi
rm -f "$status" "$out/$name.h5".tmp.*  # the leftovers of an interrupted attempt

start=$(date +%s.%N)
"$offline" --reference="$recording" --out="$out/$name.h5" "$@" >"$log" 2>&1
code=$?
end=$(date +%s.%N)
wall=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.1f", b - a }')
tmp="$status.tmp.$$"
printf 'exit=%s\nwall=%s\nrun=%s\nrecording=%s\n' "$code" "$wall" "${BATCH_RUN_ID:-}" "$recording" >"$tmp" &&
  mv -f "$tmp" "$status"
case $code in
  0) echo "$name: solved in $wall s" ;;
  1) echo "$name: not converged (exit 1) after $wall s; see $log" ;;
  *) echo "$name: failed (exit $code): $(grep -m 1 '^cms_offline: ' "$log" || tail -n 1 "$log")" ;;
esac
exit "$code"
