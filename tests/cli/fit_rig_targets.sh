#!/usr/bin/env bash
# `ipamacs fit rig --targets` end to end on a small target set: the 1 mN sliding offset of the
# reference rig with the twin's needle (its lever arm 9.7245 mm, data/calibration/
# published_needle.calib) as the target, the lever arm fitted back from the plate's 27 mm; the fitted rig and wedge calibration it writes reproduce the targets; --run
# with --targets, and --out-wedge-calib without a free wedge-sensor key, are refused (status 1,
# nothing written).
#   tests/cli/fit_rig_targets.sh IPAMACS SOURCE_DIR WORK_DIR
set -euo pipefail
IPAMACS="$1"; SRC="$2"; WORK="$3"
rm -rf "$WORK"; mkdir -p "$WORK"; cd "$WORK"
printf '[rig]\nbase = "%s/data/rig/reference.toml"\n[setups.wedge.sensor.z]\nl_ofs_mm = 9.724496\n' \
  "$SRC" > truth.toml
"$IPAMACS" experiment reproduce --rig truth.toml \
  --wedge-calib "$SRC/data/calibration/published_needle.calib" --only wedge.1mN.v5.offset_pct \
  --seeds 1 --out made > /dev/null 2>&1
off=$(awk -F, '$1 == "wedge.1mN.v5.offset_pct" { print $6 }' made/report.csv)
printf '"wedge.1mN.v5.offset_pct" = %s\n' "$off" > targets.toml
"$IPAMACS" fit rig --targets targets.toml --rig "$SRC/data/rig/reference.toml" \
  --free setups.wedge.sensor.z.l_ofs_mm=5:27 --seeds 1 --global-evaluations 15 \
  --local-evaluations 15 --out twin.toml --out-wedge-calib needle.calib 2> progress.txt | tee fit.txt
grep -q '^\[setups.wedge.sensor.z\]$' twin.toml
grep -q '^# Written by: ipamacs fit rig --targets targets.toml' twin.toml
l=$(sed -n 's/^l_ofs_mm = //p' twin.toml)
# The offset is ∝ k_F(l), ~7 % per mm near 10 mm, and the fit's seed is the target's: the lever
# arm back within 0.1 mm (0.7 % of the offset).
awk -v l="$l" 'BEGIN { exit !(l > 9.62 && l < 9.82) }' || { echo "l_ofs $l"; exit 1; }
# The wedge calibration describes the fitted setup's sensor: its z l_ofs is the rig's.
lc=$(grep '^z-koef' needle.calib | sed -n 's/.*l_ofs=\([^,]*\),.*/\1/p')
awk -v a="$l" -v b="$lc" 'BEGIN { d = a - b; exit !(d < 1e-6 && d > -1e-6) }' ||
  { echo "calibration l_ofs $lc, rig $l"; exit 1; }
"$IPAMACS" experiment reproduce --rig twin.toml --wedge-calib needle.calib --published targets.toml \
  --only wedge.1mN.v5.offset_pct --seeds 1 --out check > /dev/null 2>&1
grep -q 'wedge.1mN.v5.offset_pct.*within' check/report.md
set +e
"$IPAMACS" fit rig --targets targets.toml --run a.txt=b.tsv --rig "$SRC/data/rig/reference.toml" \
  --free command_path.latency_s=0:0.01 --out refused.toml > /dev/null 2> refused.txt
s1=$?
"$IPAMACS" fit rig --targets targets.toml --rig "$SRC/data/rig/reference.toml" \
  --free command_path.latency_s=0:0.01 --global-evaluations 1 --local-evaluations 0 --seeds 1 \
  --out-wedge-calib refused.calib > /dev/null 2> refused2.txt
s2=$?
set -e
[ "$s1" -eq 1 ] && [ ! -e refused.toml ] || { echo "--run with --targets: status $s1"; exit 1; }
grep -q -- '--targets and --run' refused.txt
[ "$s2" -eq 1 ] && [ ! -e refused.calib ] || { echo "--out-wedge-calib: status $s2"; exit 1; }
echo OK
