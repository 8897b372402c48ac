#!/usr/bin/env bash
# lint.tidy.selftest: tidy_part.py reports a finding in a unit tidied inside a unity file,
# and in units that had to be tidied one by one (two of them define the same internal
# name), and passes a clean part. A lint that cannot fail would pass anything.
#   tidy_selftest.sh SOURCE_DIR
set -uo pipefail
src=${1:?"usage: tidy_selftest.sh SOURCE_DIR"}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# The repository's .clang-tidy; a path with /tools/ in it, which its HeaderFilterRegex takes.
root="$work/repo"
mkdir -p "$root/tools/probe" "$root/build"
cp "$src/.clang-tidy" "$root/"
cat >"$root/tools/probe/clean.cpp" <<'CPP'
namespace probe {
int twice(int x) {
  return 2 * x;
}
}  // namespace probe
CPP
cat >"$root/tools/probe/rounding.cpp" <<'CPP'
namespace probe {
int rounded(double x) {
  return static_cast<int>(x + 0.5);
}
}  // namespace probe
CPP
database() {
  local first=1 unit
  printf '['
  for unit in "$@"; do
    ((first)) || printf ','
    first=0
    printf '{"directory":"%s","file":"%s","command":"c++ -std=c++20 -c %s -o %s.o"}' \
      "$root/build" "$root/tools/probe/$unit" "$root/tools/probe/$unit" "$unit"
  done
  printf ']\n'
}
status=0
options=()  # tidy_part.py's options after PART
expect() {  # expect WHAT EXIT PATTERN...: tidy_part.py on tools/probe exits EXIT, prints each
  local what=$1 want=$2 out got=0 pattern missing=0
  shift 2
  out=$(/usr/bin/python3 "$src/tests/lint/tidy_part.py" "$root" "$root/build" tools/probe \
    "${options[@]}" 2>&1) || got=$?
  for pattern in "$@"; do grep -qE "$pattern" <<<"$out" || missing=1; done
  if [[ $got -ne $want ]] || ((missing)); then
    echo "FAIL: $what: exit $got (want $want), output:"
    echo "$out"
    status=1
  else
    echo "ok: $what"
  fi
}

database clean.cpp rounding.cpp >"$root/build/compile_commands.json"
expect "a finding inside a unity file" 1 "rounding.cpp:3:.*bugprone-incorrect-roundings"

cat >"$root/tools/probe/clash.cpp" <<'CPP'
namespace probe {
namespace {
int helper() {
  return 1;
}
}  // namespace
int one() {
  return helper();
}
}  // namespace probe
CPP
sed 's/return 1;/return 2;/; s/int one()/int two()/' "$root/tools/probe/clash.cpp" >"$root/tools/probe/clash2.cpp"
database clash.cpp clash2.cpp rounding.cpp >"$root/build/compile_commands.json"
expect "a finding when the units must be tidied one by one" 1 "tidied one by one" \
  "rounding.cpp:3:.*bugprone-incorrect-roundings"

rm "$root/tools/probe/rounding.cpp"
database clean.cpp clash.cpp clash2.cpp >"$root/build/compile_commands.json"
expect "a clean part" 0 "3 translation units under tools/probe tidy"

# A cross build (the Cortex-M4F sub-build): clang-tidy needs the GCC cross compiler's target and
# headers to parse its units at all (<array> is the cross libstdc++'s), then finds what it finds.
cross=$(command -v arm-none-eabi-g++ || true)
if [[ -n "$cross" ]]; then
  cat >"$root/tools/probe/target.cpp" <<'CPP'
#include <array>
namespace probe {
int rounded(std::array<double, 1> x) {
  return static_cast<int>(x[0] + 0.5);
}
}  // namespace probe
CPP
  printf '[{"directory":"%s","file":"%s","command":"%s -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -std=c++20 -c %s -o target.o"}]\n' \
    "$root/build" "$root/tools/probe/target.cpp" "$cross" "$root/tools/probe/target.cpp" \
    >"$root/build/compile_commands.json"
  options=(--cross-compiler "$cross")
  expect "a finding in a cross-compiled unit" 1 "target.cpp:4:.*bugprone-incorrect-roundings"
  options=()
  expect "a cross-compiled unit without --cross-compiler: not parsed, reported" 1 \
    "'array' file not found"
  options=(--cross-compiler "$root/no-such-g++")
  expect "a cross compiler that is not there" 2 "cross compiler .*no-such-g\+\+"
else
  echo "skipped: the cross cases (no arm-none-eabi-g++; tools/flyshift setup installs it)"
fi
exit $status
