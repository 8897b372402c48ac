#!/usr/bin/env bash
# The `lint` test: clang-format on every project source, clang-tidy (the repository's
# .clang-tidy) on every project translation unit outside tests/. Fails on any finding.
#   run-lint.sh SOURCE_DIR BUILD_DIR
set -uo pipefail
src=$1
build=$2
cd "$src" || exit 2
status=0

mapfile -t sources < <(find firmware hal model tools tests -type f \( -name '*.cpp' -o -name '*.hpp' \) \
  -not -path '*/build/*' 2>/dev/null | sort)
if ((${#sources[@]} == 0)); then
  echo "lint: no sources found under $src" >&2
  exit 2
fi
if ! clang-format --dry-run --Werror "${sources[@]}"; then
  echo "lint: clang-format findings above (fix with: clang-format -i FILE)" >&2
  status=1
fi

[[ -f "$build/compile_commands.json" ]] || { echo "lint: no $build/compile_commands.json" >&2; exit 2; }
# Translation units of project code (tests are formatted, not tidied: GoogleTest's macros
# trip most of the guidelines checks by design).
mapfile -t units < <(printf '%s\n' "${sources[@]}" | grep -E '\.cpp$' | grep -vE '^tests/')
jobs=$(nproc 2>/dev/null || echo 2)
log=$(mktemp)
printf '%s\n' "${units[@]}" |
  xargs -P "$jobs" -I{} clang-tidy --quiet -p "$build" --extra-arg=-Wno-unknown-warning-option \
    "$src/{}" >"$log" 2>/dev/null
if grep -qE '(warning|error):' "$log"; then
  grep -E -A3 '(warning|error):' "$log" >&2
  echo "lint: clang-tidy findings above" >&2
  status=1
fi
rm -f "$log"
((status == 0)) && echo "lint: ${#sources[@]} files formatted, ${#units[@]} translation units tidy"
exit $status
