#!/usr/bin/env bash
# The sanitizer build: build-asan/ with AddressSanitizer (leaks included) and
# UndefinedBehaviorSanitizer (RelWithDebInfo, warnings are errors), then every test label but slurm
# on it: unit, config, verification, service, schema, tools (the CLI, the catalogue's SQLite, the
# manifest parser, the worker's fork and locks run sanitized through build-asan/bin/spoutdem).
# Any sanitizer report fails its test (halt_on_error). Not part of CI's default run (tools/test.sh
# --sanitize adds it): on two cores it takes well over CI's budget; run it before a release or
# after touching memory-sensitive code.
# Usage: tools/sanitize.sh [CTEST ARGS...]   e.g. tools/sanitize.sh -L unit
# Environment: SPOUTDEM_JOBS (build and test processes, default nproc).
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${SPOUTDEM_JOBS:-$(nproc 2>/dev/null || echo 2)}
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSPOUTDEM_WERROR=ON \
  -DSPOUTDEM_SANITIZE=address,undefined -DSPOUTDEM_BUILD_TESTS=ON \
  -DSPOUTDEM_BUILD_BENCHMARKS=OFF >/dev/null
start=$(date +%s)
cmake --build build-asan -j"$JOBS"
built=$(date +%s)
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:halt_on_error=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
if [ $# -eq 0 ]; then set -- -LE slurm; fi
rc=0
ctest --test-dir build-asan --output-on-failure -j"$JOBS" --timeout 3600 "$@" || rc=$?
done_at=$(date +%s)
echo "sanitize: build $((built - start)) s, tests $((done_at - built)) s"
exit "$rc"
