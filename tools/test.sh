#!/usr/bin/env bash
# One command from a fresh Debian 12: install, build (warnings are errors), run the whole suite.
# Options: --sanitize  also build build-asan/ with address+undefined sanitizers and run the
#                      unit and verification tests there.
set -euo pipefail
cd "$(dirname "$0")/.."
# The Slurm tests (label slurm) start a single-node Slurm from Debian's packages
# (tools/slurm-single-node.sh): slurmctld, slurmd, slurm-client, munge.
SPOUTDEM_EXTRA_PACKAGES="slurmctld slurmd slurm-client munge" tools/setup.sh
JOBS=$(nproc 2>/dev/null || echo 2)
ctest --test-dir build --output-on-failure -j"$JOBS" --timeout 600
if [ "${1:-}" = "--sanitize" ]; then
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSPOUTDEM_WERROR=ON \
    -DSPOUTDEM_SANITIZE=address,undefined -DSPOUTDEM_BUILD_BENCHMARKS=OFF >/dev/null
  cmake --build build-asan -j"$JOBS"
  ctest --test-dir build-asan --output-on-failure -j"$JOBS" -L 'unit|verification'
fi
