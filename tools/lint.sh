#!/usr/bin/env bash
# The format and tidy checks of the C++ files (.clang-format, .clang-tidy); fails on a violation.
# Usage: tools/lint.sh [--all] [BASE]
#   the files changed against BASE (a git revision; default origin/main, or HEAD~1 without that
#   remote or on it), the working tree's changes and new files included; --all: every tracked
#   C++ file.
#   - clang-format --dry-run -Werror on each .cpp/.hpp;
#   - clang-tidy -p build (build/compile_commands.json: configure build/ first, tools/setup.sh)
#     with every warning an error, on each .cpp that the build compiles, and for each header on
#     the .cpp of the same name in its module's src/ folder (the project's headers are checked
#     where they are included: HeaderFilterRegex in .clang-tidy).
# Environment: SPOUTDEM_LINT_BUILD (the build folder, default build), SPOUTDEM_LINT_JOBS
# (clang-tidy processes at once, default nproc).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${SPOUTDEM_LINT_BUILD:-build}
JOBS=${SPOUTDEM_LINT_JOBS:-$(nproc 2>/dev/null || echo 2)}

all=0
base=""
for arg in "$@"; do
  case "$arg" in
    --all) all=1 ;;
    -h | --help) sed -n '2,14p' "$0"; exit 0 ;;
    *) base="$arg" ;;
  esac
done

if [ "$all" = 1 ]; then
  mapfile -t files < <(git ls-files '*.cpp' '*.hpp')
  what="all C++ files"
else
  if [ -z "$base" ]; then
    if git rev-parse -q --verify origin/main >/dev/null; then
      base=origin/main
    elif git rev-parse -q --verify HEAD~1 >/dev/null; then
      base=HEAD~1
    else
      base=HEAD
    fi
  fi
  from=$(git merge-base "$base" HEAD 2>/dev/null || git rev-parse "$base")
  # On the base itself (CI on main after a merge) the last commit is what changed.
  if [ "$from" = "$(git rev-parse HEAD)" ] && git diff --quiet HEAD &&
    git rev-parse -q --verify HEAD~1 >/dev/null; then
    from=$(git rev-parse HEAD~1)
    base=HEAD~1
  fi
  mapfile -t files < <({
    git diff --name-only --diff-filter=d "$from" -- '*.cpp' '*.hpp'
    git ls-files --others --exclude-standard -- '*.cpp' '*.hpp'
  } | sort -u)
  what="C++ files changed against $base"
fi
if [ ${#files[@]} -eq 0 ]; then
  echo "lint: no $what"
  exit 0
fi
echo "lint: ${#files[@]} $what"

status=0
CLANG_FORMAT=$(command -v clang-format || command -v clang-format-14 || true)
CLANG_TIDY=$(command -v clang-tidy || command -v clang-tidy-14 || true)
if [ -z "$CLANG_FORMAT" ] || [ -z "$CLANG_TIDY" ]; then
  echo "lint: clang-format and clang-tidy are needed (tools/setup.sh installs them)" >&2
  exit 2
fi

if ! "$CLANG_FORMAT" --style=file --dry-run -Werror "${files[@]}"; then
  echo "lint: not formatted as .clang-format says (clang-format -i FILE)" >&2
  status=1
fi

db="$BUILD/compile_commands.json"
if [ ! -f "$db" ]; then
  echo "lint: $db missing: configure $BUILD first (tools/setup.sh)" >&2
  exit 2
fi
units=()
for f in "${files[@]}"; do
  case "$f" in
    *.cpp) unit="$f" ;;
    include/spoutdem/*/*.hpp)
      module=${f#include/spoutdem/}
      module=${module%%/*}
      unit="src/$module/$(basename "$f" .hpp).cpp"
      ;;
    src/*/*.hpp) unit="${f%.hpp}.cpp" ;;
    *) unit="" ;;
  esac
  [ -n "$unit" ] && [ -f "$unit" ] && grep -q "\"file\": \"$PWD/$unit\"" "$db" && units+=("$unit")
done
if [ ${#units[@]} -gt 0 ]; then
  mapfile -t units < <(printf '%s\n' "${units[@]}" | sort -u)
  echo "lint: clang-tidy on ${#units[@]} translation units"
  # GCC's warning options that clang does not know are not findings.
  if ! printf '%s\n' "${units[@]}" |
    xargs -P "$JOBS" -n 1 "$CLANG_TIDY" -p "$BUILD" --quiet --warnings-as-errors='*' \
      --extra-arg=-Wno-unknown-warning-option; then
    echo "lint: clang-tidy found violations of .clang-tidy" >&2
    status=1
  fi
fi
[ "$status" = 0 ] && echo "lint: clean"
exit "$status"
