#!/usr/bin/env bash
# scripts/batch_offline.sbatch (docs/batch.md) as a 3-task Slurm job array on a private single-node
# cluster: munged, slurmctld and slurmd started here with a generated slurm.conf, on free loopback
# ports, in a temporary directory, and stopped at the end. Checks that task i solved recording i of the
# list (scripts/batch_list.sh pick), the outputs, and the summary. Exit 77 (ctest: skipped) with the
# reason only if Slurm or munge is not installed or this is not root (slurmd launches jobs as root).
# Run by ctest from the source directory with CMS_BIN_DIR.
set -uo pipefail
bin=${CMS_BIN_DIR:?CMS_BIN_DIR must name the bin/ directory of the build}
repo=$(pwd)
for tool in munged munge slurmctld slurmd sbatch squeue scontrol sinfo; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    echo "SKIP: $tool is not installed (Debian packages slurmctld slurmd slurm-client munge; scripts/setup.sh)"
    exit 77
  fi
done
if [ "$(id -u)" -ne 0 ]; then
  echo "SKIP: not root: slurmd needs root to launch the jobs of a private cluster"
  exit 77
fi

tmp=$(mktemp -d "${TMPDIR:-/tmp}/cms_slurm_test.XXXXXX")
chmod 755 "$tmp"
stop_daemons() {  # the daemons this test started, by their pid files; bounded wait, then SIGKILL
  local f pids=() pid i
  for f in slurmd slurmctld munged; do
    [ -f "$tmp/$f.pid" ] && pids+=("$(cat "$tmp/$f.pid")")
  done
  for pid in "${pids[@]}"; do
    kill "$pid" 2>/dev/null
    for i in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.2; done
    kill -KILL "$pid" 2>/dev/null
  done
  rm -rf "$tmp"
}
trap stop_daemons EXIT
fail() {
  echo "FAIL: $*"
  for log in "$tmp"/slurmctld.log "$tmp"/slurmd.log "$tmp"/munged.log; do
    [ -f "$log" ] && { echo "--- $log"; tail -n 20 "$log"; }
  done
  exit 1
}
free_port() {
  /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

# ---- the private cluster.
dd if=/dev/urandom of="$tmp/munge.key" bs=1024 count=1 2>/dev/null
chmod 600 "$tmp/munge.key"
munged --force --key-file="$tmp/munge.key" --socket="$tmp/munge.sock" --log-file="$tmp/munged.log" \
  --pid-file="$tmp/munged.pid" --seed-file="$tmp/munged.seed" || fail "munged did not start"
node=$(hostname -s)
ctld_port=$(free_port)
slurmd_port=$(free_port)
[ "$ctld_port" != "$slurmd_port" ] || slurmd_port=$((ctld_port + 1))
mkdir -p "$tmp/state" "$tmp/spool"
cat >"$tmp/slurm.conf" <<EOF
ClusterName=cmstest
SlurmctldHost=$node(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
AuthInfo=socket=$tmp/munge.sock
CredType=cred/munge
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
ReturnToService=2
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
NodeName=$node NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=cmstest Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$tmp/slurm.conf"
slurmctld -f "$SLURM_CONF" -c || fail "slurmctld did not start"
slurmd -f "$SLURM_CONF" -N "$node" || fail "slurmd did not start"
for i in $(seq 1 60); do
  [ "$(sinfo -h -o %t 2>/dev/null)" = idle ] && break
  sleep 0.5
done
[ "$(sinfo -h -o %t 2>/dev/null)" = idle ] || fail "the node did not become idle: $(sinfo 2>&1)"
echo "ok: single-node cluster up (node $node, ports $ctld_port, $slurmd_port)"

# ---- three recordings and the array.
mkdir -p "$tmp/in" "$tmp/out"
for name in a_fx:f_x b_fy:f_y c_fz:f_z; do
  "$bin/cms_signal" --shape=doublet --channel="${name#*:}" --amplitude=2 --duration=1 --lead_in=0.5 --tail=0.5 \
    --out="$tmp/in/${name%%:*}.h5" >/dev/null || fail "cms_signal"
done
bash "$repo/scripts/batch_list.sh" entries "$tmp/in" >"$tmp/list.txt"
[ "$(bash "$repo/scripts/batch_list.sh" count "$tmp/list.txt")" = 3 ] || fail "the list has not 3 entries"
export CMS_OFFLINE="$bin/cms_offline"
sbatch --test-only --array=0-2 "$repo/scripts/batch_offline.sbatch" "$tmp/list.txt" "$tmp/out" >/dev/null 2>&1 ||
  fail "sbatch --test-only refused the script"
job=$(sbatch --parsable --array=0-2 --output="$tmp/slurm-%A_%a.out" \
  "$repo/scripts/batch_offline.sbatch" "$tmp/list.txt" "$tmp/out" --tol=1e-6) || fail "sbatch failed"
job=${job%%;*}
echo "ok: submitted array job $job"
for i in $(seq 1 600); do
  [ -z "$(squeue -h -j "$job" 2>/dev/null)" ] && break
  sleep 0.5
done
[ -z "$(squeue -h -j "$job" 2>/dev/null)" ] || fail "the array did not finish within 300 s: $(squeue)"

for i in 0 1 2; do
  recording=$(bash "$repo/scripts/batch_list.sh" pick "$tmp/list.txt" "$i")
  name=$(bash "$repo/scripts/batch_list.sh" name "$recording")
  out_file="$tmp/slurm-${job}_$i.out"
  [ -f "$out_file" ] || fail "task $i wrote no $out_file"
  grep -q "^$name: solved in " "$out_file" || fail "task $i did not solve $name: $(cat "$out_file")"
  [ -f "$tmp/out/$name.h5" ] || fail "no $tmp/out/$name.h5"
  echo "ok: task $i solved $name"
done
bash "$repo/scripts/batch_list.sh" summary "$tmp/list.txt" "$tmp/out" >"$tmp/summary.txt"
code=$?
cat "$tmp/summary.txt"
[ "$code" = 0 ] || fail "summary exit $code"
grep -q "3 of 3 recordings solved" "$tmp/summary.txt" || fail "summary"
grep -Eq '^\| a_fx \| solved \| [0-9]+ \| ' "$tmp/summary.txt" || fail "summary row of a_fx"

# A task whose index is past the list fails with exit 2 (and the others are not disturbed).
job=$(sbatch --parsable --array=3 --output="$tmp/slurm-%A_%a.out" \
  "$repo/scripts/batch_offline.sbatch" "$tmp/list.txt" "$tmp/out") || fail "sbatch failed"
job=${job%%;*}
for i in $(seq 1 120); do
  [ -z "$(squeue -h -j "$job" 2>/dev/null)" ] && break
  sleep 0.5
done
grep -q "out of range" "$tmp/slurm-${job}_3.out" || fail "task 3 of a 3-line list: $(cat "$tmp/slurm-${job}_3.out")"
echo "ok: an index past the list is refused"
echo "all checks passed"
