#!/usr/bin/env bash
# The recordings of a batch and their results (docs/batch.md), shared by scripts/batch_offline.sh (GNU
# parallel) and scripts/batch_offline.sbatch (a Slurm job array), so that both map an index to the same
# recording and read the same results.
#   batch_list.sh entries IN_DIR|LIST_FILE     the recordings, one absolute path a line, in index order
#   batch_list.sh count IN_DIR|LIST_FILE       how many
#   batch_list.sh pick LIST_FILE INDEX         the recording of 0-based INDEX (SLURM_ARRAY_TASK_ID)
#   batch_list.sh name RECORDING               its output name: the file name without .h5 or .csv
#   batch_list.sh summary IN_DIR|LIST_FILE OUT_DIR
#                                              the table (recording, status, iterations, objective, wall
#                                              time) and the failures; exit 0 if every one was solved
# A directory gives its *.h5 and *.csv files (not its subdirectories) sorted by name (C locale). A list
# file gives one recording a line; blank lines and lines starting with # are skipped, and a relative path
# is relative to the list file's directory. Exit codes: 0, 1 (summary: some recording not solved), 2 bad
# arguments.
# Sourced (by the other batch scripts) it only defines the functions.

# The per-recording files under OUT_DIR: NAME.h5 (cms_offline's output, written atomically),
# logs/NAME.log (its stdout and stderr), logs/NAME.status (written by batch_job.sh once cms_offline has
# exited: exit=, wall=, run=, recording=).

batch_fail() {
  echo "$(basename "${BASH_SOURCE[-1]}"): $*" >&2
  return 2
}

# The recordings of a directory or a list file, one absolute path a line.
batch_entries() {
  local source=$1
  if [ -d "$source" ]; then
    local dir
    dir=$(cd "$source" && pwd) || return 2
    find "$dir" -maxdepth 1 -type f \( -name '*.h5' -o -name '*.csv' \) -print | LC_ALL=C sort
  elif [ -f "$source" ] && [ -r "$source" ]; then
    local base line
    base=$(cd "$(dirname "$source")" && pwd) || return 2
    while IFS= read -r line || [ -n "$line" ]; do
      line=${line%$'\r'}
      line="${line#"${line%%[![:space:]]*}"}"  # leading blanks
      line="${line%"${line##*[![:space:]]}"}"  # trailing blanks
      [ -z "$line" ] && continue
      [ "${line:0:1}" = "#" ] && continue
      case $line in
        /*) printf '%s\n' "$line" ;;
        *) printf '%s\n' "$base/$line" ;;
      esac
    done <"$source"
  else
    batch_fail "$source: neither a directory nor a readable list file"
  fi
}

batch_count() {
  local entries
  entries=$(batch_entries "$1") || return 2
  if [ -z "$entries" ]; then echo 0; else printf '%s\n' "$entries" | wc -l; fi
}

# The recording of 0-based index $2 of list $1.
batch_pick() {
  local list=$1 index=$2 entries count
  case $index in
    '' | *[!0-9]*) batch_fail "index '$index' is not a non-negative integer"; return 2 ;;
  esac
  entries=$(batch_entries "$list") || return 2
  count=$(batch_count "$list") || return 2
  if [ "$index" -ge "$count" ]; then
    batch_fail "index $index is out of range: $list has $count recordings (0..$((count - 1)))"
    return 2
  fi
  printf '%s\n' "$entries" | sed -n "$((index + 1))p"
}

batch_name() {
  local name
  name=$(basename "$1")
  name=${name%.h5}
  name=${name%.csv}
  printf '%s\n' "$name"
}

# cms_offline: $CMS_OFFLINE, else build/bin/cms_offline of the repository these scripts are in, else the
# one on the PATH.
batch_find_offline() {
  local here repo
  here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
  repo=$(dirname "$here")
  if [ -n "${CMS_OFFLINE:-}" ]; then
    [ -x "$CMS_OFFLINE" ] || { batch_fail "CMS_OFFLINE=$CMS_OFFLINE is not an executable"; return 2; }
    printf '%s\n' "$CMS_OFFLINE"
  elif [ -x "$repo/build/bin/cms_offline" ]; then
    printf '%s\n' "$repo/build/bin/cms_offline"
  elif command -v cms_offline >/dev/null 2>&1; then
    command -v cms_offline
  else
    batch_fail "cms_offline not found: neither $repo/build/bin/cms_offline nor on the PATH (or set CMS_OFFLINE)"
  fi
}

# Value of key $2 in status file $1 ("" if absent).
batch_status_value() {
  sed -n "s/^$2=//p" "$1" 2>/dev/null | head -n 1
}

# True if the recording named $2 is finished in OUT_DIR $1: solved (exit 0) and its output present.
batch_is_done() {
  local status="$1/logs/$2.status"
  [ -f "$status" ] && [ "$(batch_status_value "$status" exit)" = 0 ] && [ -f "$1/$2.h5" ]
}

# The summary table of the recordings of $1 in OUT_DIR $2. $BATCH_RUN_ID, if set, marks the recordings
# solved by this run; those solved by an earlier one read "solved (earlier run)".
batch_summary() {
  local source=$1 out=$2 entries recording name status log code line iterations objective wall state
  local total=0 solved=0 failures=()
  entries=$(batch_entries "$source") || return 2
  printf '| recording | status | iterations | objective | wall time [s] |\n|---|---|---|---|---|\n'
  while IFS= read -r recording; do
    [ -z "$recording" ] && continue
    name=$(batch_name "$recording")
    status="$out/logs/$name.status"
    log="$out/logs/$name.log"
    total=$((total + 1))
    iterations=- objective=- wall=-
    # cms_offline's summary line: "status solved (Ipopt: ...), 23 iterations, objective 0.0123, wall time ..."
    line=$(grep -m 1 '^status .* iterations, objective ' "$log" 2>/dev/null || true)
    if [ -n "$line" ]; then
      iterations=$(printf '%s\n' "$line" | sed -n 's/.*, \([0-9]*\) iterations, .*/\1/p')
      objective=$(printf '%s\n' "$line" | sed -n 's/.* iterations, objective \([^,]*\), .*/\1/p')
    fi
    if [ -f "$status" ]; then
      code=$(batch_status_value "$status" exit)
      wall=$(batch_status_value "$status" wall)
    else
      code=
    fi
    if [ "$code" = 0 ] && [ -f "$out/$name.h5" ]; then
      state=solved
      if [ -n "${BATCH_RUN_ID:-}" ] && [ "$(batch_status_value "$status" run)" != "$BATCH_RUN_ID" ]; then
        state="solved (earlier run)"
      fi
      solved=$((solved + 1))
    elif [ -z "$code" ]; then
      state="not run"
      failures+=("$name: not run or interrupted (no $status)")
    else
      case $code in
        1) state="not converged (exit 1: $(printf '%s\n' "$line" | sed -n 's/^status \([^ ]*\) .*/\1/p'))" ;;
        2) state="bad input (exit 2)" ;;
        *) state="failed (exit $code)" ;;
      esac
      failures+=("$name: $(grep -m 1 '^cms_offline: ' "$log" 2>/dev/null || tail -n 1 "$log" 2>/dev/null) (log: $log)")
    fi
    printf '| %s | %s | %s | %s | %s |\n' "$name" "$state" "${iterations:--}" "${objective:--}" "${wall:--}"
  done <<<"$entries"
  echo
  echo "$solved of $total recordings solved"
  if [ ${#failures[@]} -gt 0 ]; then
    echo "failed:"
    printf '  %s\n' "${failures[@]}"
    return 1
  fi
  return 0
}

if [ "${BASH_SOURCE[0]}" = "$0" ]; then
  set -uo pipefail
  usage="usage: batch_list.sh entries|count SOURCE | pick LIST INDEX | name RECORDING | summary SOURCE OUT_DIR"
  command=${1:-}
  case $command in
    entries) [ $# -eq 2 ] || { echo "$usage" >&2; exit 2; }; batch_entries "$2" ;;
    count) [ $# -eq 2 ] || { echo "$usage" >&2; exit 2; }; batch_count "$2" ;;
    pick) [ $# -eq 3 ] || { echo "$usage" >&2; exit 2; }; batch_pick "$2" "$3" ;;
    name) [ $# -eq 2 ] || { echo "$usage" >&2; exit 2; }; batch_name "$2" ;;
    summary)
      [ $# -eq 3 ] || { echo "$usage" >&2; exit 2; }
      [ -d "$3" ] || { echo "batch_list.sh: $3: no such output directory" >&2; exit 2; }
      batch_summary "$2" "$3"
      ;;
    *) echo "$usage" >&2; exit 2 ;;
  esac
fi
