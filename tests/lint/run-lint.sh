#!/usr/bin/env bash
# The `lint.*` tests: clang-format on every project source; clang-tidy (the repository's
# .clang-tidy) on the project translation units of one part of the tree outside tests/.
# Fails on any finding.
#   run-lint.sh format SOURCE_DIR BUILD_DIR
#   run-lint.sh tidy SOURCE_DIR BUILD_DIR PART [--exclude PART...]
set -uo pipefail
mode=${1:-}
src=${2:-}
build=${3:-}
[[ "$mode" == format || "$mode" == tidy ]] || { echo "usage: run-lint.sh format|tidy SOURCE_DIR BUILD_DIR [PART [--exclude PART...]]" >&2; exit 2; }
cd "$src" || exit 2

if [[ "$mode" == format ]]; then
  mapfile -t sources < <(find firmware hal model tools tests -type f \( -name '*.cpp' -o -name '*.hpp' \) \
    -not -path '*/build/*' 2>/dev/null | sort)
  if ((${#sources[@]} == 0)); then
    echo "lint: no sources found under $src" >&2
    exit 2
  fi
  if ! clang-format --dry-run --Werror "${sources[@]}"; then
    echo "lint: clang-format findings above (fix with: clang-format -i FILE)" >&2
    exit 1
  fi
  echo "lint: ${#sources[@]} files formatted"
  exit 0
fi

part=${4:?"run-lint.sh tidy: which part of the tree?"}
shift 4
excluded=()
if [[ "${1:-}" == --exclude ]]; then
  shift
  excluded=("$@")
fi
[[ -f "$build/compile_commands.json" ]] || { echo "lint: no $build/compile_commands.json" >&2; exit 2; }
# Translation units of project code (tests are formatted, not tidied: GoogleTest's macros
# trip most of the guidelines checks by design), and only those the build compiles.
mapfile -t units < <(find "$part" -type f -name '*.cpp' -not -path '*/build/*' | sort |
  while read -r unit; do
    for skip in "${excluded[@]}"; do [[ "$unit" == "$skip"/* ]] && continue 2; done
    grep -qF "\"file\": \"$src/$unit\"" "$build/compile_commands.json" && printf '%s\n' "$unit"
  done)
if ((${#units[@]} == 0)); then
  echo "lint: no translation units under $part"
  exit 0
fi
jobs=$(nproc 2>/dev/null || echo 2)
log=$(mktemp)
printf '%s\n' "${units[@]}" |
  xargs -P "$jobs" -I{} clang-tidy --quiet -p "$build" --extra-arg=-Wno-unknown-warning-option \
    "$src/{}" >"$log" 2>/dev/null
status=0
if grep -qE '(warning|error):' "$log"; then
  grep -E -A3 '(warning|error):' "$log" >&2
  echo "lint: clang-tidy findings above" >&2
  status=1
fi
rm -f "$log"
((status == 0)) && echo "lint: ${#units[@]} translation units under $part tidy"
exit $status
