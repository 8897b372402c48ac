#!/usr/bin/env bash
# The deployment of flyshift-tcu, as a target's integrator gets it:
#   1. cmake --install --component tcu --prefix P: P/bin/flyshift-tcu, the default
#      calibration in P/share/flyshift/calibration, the systemd template unit in
#      P/lib/systemd/system naming P's paths (systemd-analyze verify, where present);
#   2. cpack -G DEB in the build directory: the .deb holds the same three files under /usr
#      (dpkg-deb -c), its control fields are right (dpkg-deb -f / -I), its unit names /usr.
#   check-package.sh BUILD_DIR SOURCE_DIR WORK_DIR VERSION
set -euo pipefail
build=$1
src=$2
work=$3
version=$4
fail() { printf 'check-package: %s\n' "$*" >&2; exit 1; }
expect_line() {  # FILE LINE: the file has exactly this line
  grep -qxF -- "$2" "$1" || fail "$1 lacks the line: $2"
}

rm -rf "$work"
mkdir -p "$work"
calibration_source=$src/firmware/targets/linux/calibration/default.toml
exec_start_tail='--can %i --calibration ${FLYSHIFT_TCU_CALIBRATION} $FLYSHIFT_TCU_OPTIONS'

# 1. cmake --install
prefix=$work/prefix
cmake --install "$build" --component tcu --prefix "$prefix" >"$work/install.log" ||
  { cat "$work/install.log"; fail "cmake --install failed"; }
for file in bin/flyshift-tcu share/flyshift/calibration/default.toml \
  lib/systemd/system/flyshift-tcu@.service; do
  [[ -f "$prefix/$file" ]] || fail "cmake --install did not install $file"
done
[[ -x "$prefix/bin/flyshift-tcu" ]] || fail "bin/flyshift-tcu is not executable"
"$prefix/bin/flyshift-tcu" --help >/dev/null || fail "the installed flyshift-tcu does not run"
cmp -s "$prefix/share/flyshift/calibration/default.toml" "$calibration_source" ||
  fail "the installed default.toml is not the source's"
unit=$prefix/lib/systemd/system/flyshift-tcu@.service
expect_line "$unit" "ExecStart=$prefix/bin/flyshift-tcu $exec_start_tail"
expect_line "$unit" "Environment=FLYSHIFT_TCU_CALIBRATION=$prefix/share/flyshift/calibration/default.toml"
if command -v systemd-analyze >/dev/null; then
  # An instance of the template, verified with the installed paths (which exist).
  mkdir -p "$work/units"
  cp "$unit" "$work/units/"
  (cd "$work/units" && systemd-analyze verify --man=no ./flyshift-tcu@can0.service) \
    >"$work/verify.log" 2>&1 || { cat "$work/verify.log"; fail "systemd-analyze verify failed"; }
  if [[ -s "$work/verify.log" ]]; then
    cat "$work/verify.log"
    fail "systemd-analyze verify reports on the unit"
  fi
fi

# 2. cpack -G DEB
(cd "$build" && cpack -G DEB -B "$work/deb") >"$work/cpack.log" 2>&1 ||
  { cat "$work/cpack.log"; fail "cpack -G DEB failed"; }
deb=$work/deb/flyshift-tcu_${version}_$(dpkg --print-architecture).deb
[[ -f "$deb" ]] || { ls "$work/deb"; fail "no $deb"; }

contents=$(dpkg-deb -c "$deb")
for path in ./usr/bin/flyshift-tcu ./usr/lib/systemd/system/flyshift-tcu@.service \
  ./usr/share/flyshift/calibration/default.toml; do
  grep -qE " $path\$" <<<"$contents" || { echo "$contents"; fail "the package lacks $path"; }
done
grep -qE '^-rwxr-xr-x root/root .* \./usr/bin/flyshift-tcu$' <<<"$contents" ||
  fail "the packaged binary is not an executable owned by root"
# Nothing but the tcu component: three files.
files=$(grep -c '^-' <<<"$contents")
((files == 3)) || { echo "$contents"; fail "the package holds $files files, not 3"; }

field() { dpkg-deb -f "$deb" "$1"; }
[[ $(field Package) == flyshift-tcu ]] || fail "Package: $(field Package)"
[[ $(field Version) == "$version" ]] || fail "Version: $(field Version), not $version"
[[ $(field Architecture) == $(dpkg --print-architecture) ]] || fail "Architecture: $(field Architecture)"
[[ $(field Maintainer) == *@* ]] || fail "Maintainer: $(field Maintainer)"
[[ $(field Section) == misc ]] || fail "Section: $(field Section)"
depends=$(field Depends)
for package in iproute2 libc6 libstdc++6 libtomlplusplus3; do
  [[ ",$depends," == *[\ ,]"$package"[\ ,\(]* ]] || fail "Depends lacks $package: $depends"
done
[[ $(field Description) == *SocketCAN* ]] || fail "Description: $(field Description)"
info=$(dpkg-deb -I "$deb")
for script in postinst prerm postrm; do
  grep -qE "^ +[0-9]+ bytes, +[0-9]+ lines +\* +$script " <<<"$info" ||
    { echo "$info"; fail "no executable $script in the control archive"; }
done

root=$work/root
dpkg-deb -x "$deb" "$root"
packaged_unit=$root/usr/lib/systemd/system/flyshift-tcu@.service
expect_line "$packaged_unit" "ExecStart=/usr/bin/flyshift-tcu $exec_start_tail"
expect_line "$packaged_unit" "Environment=FLYSHIFT_TCU_CALIBRATION=/usr/share/flyshift/calibration/default.toml"
expect_line "$packaged_unit" "Environment=FLYSHIFT_CAN_BITRATE=500000"
expect_line "$packaged_unit" "Restart=always"
expect_line "$packaged_unit" "RestartSec=1"
grep -qF 'vcan*) exit 0' "$packaged_unit" || fail "the unit does not skip vcan"
grep -qF 'ip link set "$$1" up type can bitrate "$$2"' "$packaged_unit" ||
  fail "the unit does not bring the interface up at its bit rate"
cmp -s "$root/usr/share/flyshift/calibration/default.toml" "$calibration_source" ||
  fail "the packaged default.toml is not the source's"

echo "check-package: $deb: $files files, Depends: $depends"
