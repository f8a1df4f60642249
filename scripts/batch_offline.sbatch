#!/usr/bin/env bash
# The batch of scripts/batch_offline.sh as a Slurm job array (docs/batch.md): array task i runs
# cms_offline on recording i (0-based) of LIST_FILE, as scripts/batch_list.sh pick maps it, to
# OUT_DIR/NAME.h5 with its log in OUT_DIR/logs/NAME.log (scripts/batch_job.sh; a solved one is skipped).
#   bash scripts/batch_list.sh entries IN_DIR > list.txt
#   sbatch --array=0-$(( $(bash scripts/batch_list.sh count list.txt) - 1 )) \
#       scripts/batch_offline.sbatch list.txt OUT_DIR [cms_offline flags...]
#   bash scripts/batch_list.sh summary list.txt OUT_DIR     # once the array has finished
# OUT_DIR must be on a file system every node sees. The scripts are found through $CMS_SCRIPTS_DIR, else
# the path this file was submitted from (scontrol), else $SLURM_SUBMIT_DIR/scripts; cms_offline as
# batch_job.sh finds it ($CMS_OFFLINE, build/bin, PATH). A task's exit code is cms_offline's (0 solved,
# 1 not converged, 2 bad input), so sacct shows which failed.
#SBATCH --job-name=cms_offline
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%A_%a.out
set -uo pipefail

if [ $# -lt 2 ]; then
  echo "usage: sbatch --array=0-N batch_offline.sbatch LIST_FILE OUT_DIR [cms_offline flags...]" >&2
  exit 2
fi
if [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "batch_offline.sbatch: SLURM_ARRAY_TASK_ID is not set (submit it with sbatch --array=0-N)" >&2
  exit 2
fi
scripts=${CMS_SCRIPTS_DIR:-}
if [ -z "$scripts" ] && [ -n "${SLURM_JOB_ID:-}" ] && command -v scontrol >/dev/null 2>&1; then
  command_path=$(scontrol show job "$SLURM_JOB_ID" 2>/dev/null | sed -n 's/^ *Command=\([^ ]*\).*/\1/p' | head -n 1)
  [ -n "$command_path" ] && [ -f "$(dirname "$command_path")/batch_job.sh" ] && scripts=$(dirname "$command_path")
fi
[ -n "$scripts" ] || scripts="${SLURM_SUBMIT_DIR:-.}/scripts"
if [ ! -f "$scripts/batch_job.sh" ]; then
  echo "batch_offline.sbatch: $scripts/batch_job.sh not found (set CMS_SCRIPTS_DIR to the repository's scripts/)" >&2
  exit 2
fi
list=$1
out=$2
shift 2
recording=$(bash "$scripts/batch_list.sh" pick "$list" "$SLURM_ARRAY_TASK_ID") || exit 2
export BATCH_RUN_ID="slurm.${SLURM_ARRAY_JOB_ID:-${SLURM_JOB_ID:-}}"
exec bash "$scripts/batch_job.sh" "$recording" "$out" "$@"
