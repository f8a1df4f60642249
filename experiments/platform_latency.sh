#!/usr/bin/env bash
# The platform's own wake-up latency, without the project: cyclictest (Debian package rt-tests,
# installed by scripts/setup.sh) wakes a thread every INTERVAL microseconds for DURATION seconds and
# measures how late it ran. This is the floor under the live runtime's answer latency (docs/live.md,
# Speed): no program can answer sooner than the machine lets it run.
# Runs once as the live runtime runs plainly (SCHED_OTHER) and once as with --realtime (mlockall,
# SCHED_FIFO 80, CPU 1), with the machine's steal time (time the hypervisor ran something else) over
# each run from /proc/stat.
#   bash experiments/platform_latency.sh [DURATION_S] [INTERVAL_US]      (default 600 s, 1000 us)
set -euo pipefail
duration=${1:-600}
interval=${2:-1000}
command -v cyclictest > /dev/null || { echo "platform_latency.sh: needs cyclictest (bash scripts/setup.sh installs rt-tests)" >&2; exit 2; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
steal() { awk '/^cpu /{print $9}' /proc/stat; }
hz=$(getconf CLK_TCK)
echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores," \
     "load $(cut -d' ' -f1-3 /proc/loadavg); ${duration} s at ${interval} us"
printf '| run | wake-ups | p50 us | p99 us | p99.9 us | max us | over 1 ms | over 6 ms | steal s |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n'
for mode in plain realtime; do
  flags=(--priority=0 --policy=other)
  [ "$mode" = realtime ] && flags=(--mlockall --priority=80 --policy=fifo --affinity=1)
  s0=$(steal)
  # One thread; --histogram counts every wake-up by its latency in microseconds up to 30 ms (beyond: the
  # overflow count); --histfile keeps the table apart from the progress output.
  cyclictest "${flags[@]}" --threads=1 --interval="$interval" --duration="$duration" --quiet \
    --histogram=30000 --histfile="$out/$mode.hist" > "$out/$mode.txt" 2>&1
  s1=$(steal)
  awk -v mode="$mode" -v steal="$(( s1 - s0 ))" -v hz="$hz" '
    /^[0-9]/ { n[$1 + 0] = $2; total += $2; next }
    /# Histogram Overflows/ { over = $NF + 0 }
    /# Max Latencies/ { max = $NF + 0 }
    END {
      total += over
      split("0.5 0.99 0.999", q, " ")
      for (i = 0; i <= 30000; i++) {
        c += n[i]
        for (j = 1; j <= 3; j++) if (!(j in p) && c >= q[j] * total) p[j] = i
        if (i > 1000) o1 += n[i]
        if (i > 6000) o6 += n[i]
      }
      printf "| %s | %d | %d | %d | %d | %d | %d | %d | %.1f |\n", mode, total, p[1], p[2], p[3], max, o1 + over, o6 + over, steal / hz
    }' "$out/$mode.hist"
done
