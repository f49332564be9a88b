#!/usr/bin/env bash
# Start-up time of `spoutdem run` on the demo: the wall time of a run that stops after its first
# flow step (parse + validate manifest, create the run folder and catalogue, insert the particles,
# write the initial snapshot and the final checkpoint), median of N runs in a fresh root each.
# Usage: tools/bench_startup.sh [build-dir] [N]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
N=${2:-11}
BIN="$BUILD/bin/spoutdem"
[ -x "$BIN" ] || { echo "bench_startup: $BIN not built (run tools/setup.sh)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
times=()
for i in $(seq "$N"); do
  t0=$(date +%s.%N)
  "$BIN" run jobs/demo.json --root "$tmp/r$i" --set /run/end_time_s=5e-5 \
    --set /spray/nozzles/0/start_time_s=0 >/dev/null 2>&1
  t1=$(date +%s.%N)
  times+=("$(awk -v a="$t0" -v b="$t1" 'BEGIN {print b - a}')")
done
median=$(printf '%s\n' "${times[@]}" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')
awk -v n="$N" -v m="$median" 'BEGIN {printf "spoutdem run start-up (demo, %d runs): median %.1f ms\n", n, m * 1000}'
