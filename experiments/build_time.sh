#!/usr/bin/env bash
# Build time of a clean build (docs/build.md): configures a new build directory, builds every target with
# ccache disabled and JOBS parallel jobs (default: the machine's cores), and reports the wall time and,
# per translation unit, the compiler's CPU time and peak memory (GNU time through a compiler launcher).
#
#   bash experiments/build_time.sh [BUILD_DIR] [JOBS]        (default BUILD_DIR: a new temporary directory)
#
# Prints the wall time, the 20 heaviest translation units, the sum of the compile CPU time and the
# largest peak memory, and `uptime` (the figures are only as good as the machine was quiet). The raw
# per-TU figures stay in BUILD_DIR/tu_times.txt ("user_s wall_s maxrss_kB source" a line).
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$(mktemp -d)/build}
jobs=${2:-$(nproc)}
[ -e "$build/CMakeCache.txt" ] && { echo "build_time.sh: $build is already configured; give a new directory" >&2; exit 2; }
command -v /usr/bin/time > /dev/null || { echo "build_time.sh: needs GNU time (Debian package time)" >&2; exit 2; }
mkdir -p "$build"
build=$(cd "$build" && pwd)
times=$build/tu_times.txt
launcher=$build/tu_time_launcher.sh
# The launcher takes the place of ccache (CMakeLists.txt uses CCACHE_PROGRAM as the compiler launcher).
cat > "$launcher" <<EOF
#!/usr/bin/env bash
src=""; prev=""
for a in "\$@"; do [ "\$prev" = "-c" ] && src=\$a; prev=\$a; done
exec /usr/bin/time -a -o "$times" -f "%U %e %M \${src:-?}" "\$@"
EOF
chmod +x "$launcher"
: > "$times"
export CCACHE_DISABLE=1
start=$(date +%s.%N)
cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=Release -DCCACHE_PROGRAM="$launcher" > "$build/configure.log"
cmake --build "$build" -j"$jobs" > "$build/build.log" 2>&1 || { tail -20 "$build/build.log" >&2; exit 1; }
end=$(date +%s.%N)

echo "# clean build of $(git -C "$src" rev-parse --short HEAD) with $jobs jobs, ccache disabled ($(date -u +%FT%TZ))"
echo "# $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores; uptime:$(uptime | sed 's/.*up[^,]*,//')"
awk -v s="$start" -v e="$end" 'BEGIN { printf "wall time (configure + build): %.0f s (%.1f min)\n", e - s, (e - s) / 60 }'
printf '| translation unit | CPU s | max RSS MB |\n|---|---:|---:|\n'
sort -k1,1gr "$times" | head -20 | awk -v root="$src/" -v b="$build/" \
  '{ f = $4; sub(root, "", f); sub(b, "build/", f); printf "| %s | %.1f | %d |\n", f, $1, $3 / 1024 }'
awk '{ u += $1; if ($3 > m) m = $3; n++ } END { printf "%d translation units: %.0f CPU s in all, largest peak memory %d MB\n", n, u, m / 1024 }' "$times"
