#!/usr/bin/env bash
# The `lint.*` tests: clang-format on every project source; clang-tidy (the repository's
# .clang-tidy) on the project translation units of one part of the tree outside tests/
# (tidy_part.py).
# Fails on any finding.
#   run-lint.sh format SOURCE_DIR BUILD_DIR
#   run-lint.sh tidy SOURCE_DIR BUILD_DIR PART [--exclude PART...] [--cross-compiler CXX]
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

[[ -x /usr/bin/python3 ]] || { echo "lint: /usr/bin/python3 not found (tools/flyshift setup installs it)" >&2; exit 2; }
# One clang-tidy run per group of units that compile alike, as a unity file (tidy_part.py
# says why); tests are formatted, not tidied: GoogleTest's macros trip most of the
# guidelines checks by design.
exec /usr/bin/python3 "$(dirname "${BASH_SOURCE[0]}")/tidy_part.py" "$src" "$build" "${@:4}"
