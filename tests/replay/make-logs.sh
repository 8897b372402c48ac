#!/bin/sh
# The logs the replay tests share (a ctest fixture, made once per test run):
#   sil.log           every frame of a SIL run of tests/hil/data/upshift_short.toml (the TCU
#                     from its start, stamped with the steps' times: what a lockstep HIL
#                     recording holds, without the HIL_Tick frames; tests/hil shows the two
#                     agree frame for frame)
#   calibration.toml  the TCU calibration that run used (flyshift-plant --write-calibration)
# Usage: make-logs.sh FLYSHIFT_SIM FLYSHIFT_PLANT SCENARIO OUT_DIR
set -eu
sim=$1 plant=$2 scenario=$3 out=$4
mkdir -p "$out"
"$sim" closed-loop "$scenario" --no-baseline --quiet --candump "$out/sil.log.new"
"$plant" "$scenario" --write-calibration "$out/calibration.toml.new"
mv "$out/sil.log.new" "$out/sil.log"
mv "$out/calibration.toml.new" "$out/calibration.toml"
