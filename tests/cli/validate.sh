#!/usr/bin/env bash
# `ipamacs validate` end to end: the twin's wedge setup predicts a run on the same twin with
# another noise seed (consistent, exit 0) and does not predict the reference wedge rig with
# the plate (inconsistent, exit 5); the report and the measured log are written.
#   tests/cli/validate.sh IPAMACS SOURCE_DIR WORK_DIR
set -euo pipefail
IPAMACS="$1"; SRC="$2"; WORK="$3"
rm -rf "$WORK"; mkdir -p "$WORK"; cd "$WORK"
overlay() {  # NAME SEED: the twin's wedge protocol overlay, as experiment reproduce writes it
  printf '[rig]\nbase = "%s/data/rig/published.toml"\nseed = %s\nsetup = "wedge"\n[environment]\nkind = "wedge"\nsurface_z0_mm = -7.0\nwedge_angle_deg = 5.0\nfriction_coefficient = 0.1\n' "$SRC" "$2" > "$1"
}
overlay twin.toml 1
overlay other_seed.toml 7
NEEDLE="$SRC/data/calibration/published_needle.calib"
"$IPAMACS" validate "$SRC/data/patterns/wedge_force_feedback.txt" --twin twin.toml \
  --rig other_seed.toml --calib "$NEEDLE" --seeds 4 --out same > same.txt 2>&1
grep -q '| offset_pct | .* | consistent |' same.txt
[ -s same/validate.md ] && [ -s same/measured.tsv ]
set +e
"$IPAMACS" validate "$SRC/data/patterns/wedge_force_feedback.txt" --twin twin.toml \
  --twin-calib "$NEEDLE" --rig "$SRC/data/rig/wedge.toml" --seeds 4 --out plate > plate.txt 2>&1
status=$?
set -e
[ "$status" -eq 5 ] || { echo "plate: status $status"; cat plate.txt; exit 1; }
grep -q 'inconsistent with the twin' plate.txt
grep -q '| offset_pct | .* | inconsistent |' plate.txt
echo "validate: the same twin consistent, the plate rig inconsistent (status 5)"
echo OK
