#!/usr/bin/env bash
# Where the CLI finds its data (core/data_dir.h): from a folder outside the source tree the
# build tree's binary reads `--rig data/rig/published.toml` and a rig file's
# base = "data/rig/weight.toml" from its data root; a file in the working folder goes first;
# $IPAMACS_DATA_DIR replaces the data root; a name found nowhere is an error naming both places.
#   tests/cli/data_dir.sh IPAMACS WORK_DIR
set -euo pipefail
IPAMACS="$1"; WORK="$2"
rm -rf "$WORK"; mkdir -p "$WORK"; cd "$WORK"
fail() { echo "FAIL: $*"; exit 1; }
"$IPAMACS" check data/patterns/sawtooth.txt --rig data/rig/published.toml | grep 'OK, 9 patterns' > /dev/null
printf '[rig]\nbase = "data/rig/weight.toml"\n[environment]\nweight_mass_mg = 43\n' > w43.toml
"$IPAMACS" check data/patterns/sawtooth.txt --rig w43.toml | grep 'OK, 9 patterns' > /dev/null
# A pattern file of the same name in the working folder wins.
mkdir -p data/patterns
printf 'dt=1000: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=0;\n' > data/patterns/sawtooth.txt
"$IPAMACS" check data/patterns/sawtooth.txt | grep 'OK, 1 pattern' > /dev/null
# IPAMACS_DATA_DIR: another data root.
mkdir -p other/data/rig other/data/calibration
DATA="$(cd "$(dirname "$IPAMACS")/../share/ipamacs/data" && pwd)"
printf '[rig]\nbase = "%s/rig/reference.toml"\n[stage]\nmax_velocity_mm_s = 3\n' "$DATA" \
  > other/data/rig/slow.toml
cp "$DATA/calibration/reference.calib" other/data/calibration/
IPAMACS_DATA_DIR="$PWD/other" "$IPAMACS" check data/patterns/sawtooth.txt --rig data/rig/slow.toml |
  grep 'OK, 1 pattern' > /dev/null
set +e
"$IPAMACS" check data/patterns/sawtooth.txt --rig data/rig/nowhere.toml 2> nowhere.txt
s=$?
printf '[rig]\nbase = "data/rig/nowhere.toml"\n' > bad.toml
"$IPAMACS" check data/patterns/sawtooth.txt --rig bad.toml 2> bad.txt
s2=$?
set -e
[ "$s" -ne 0 ] && grep -q 'data/rig/nowhere.toml: no such rig file' nowhere.txt || { cat nowhere.txt; fail "nowhere"; }
[ "$s2" -ne 0 ] && grep -q 'bad.toml:2:8: \[rig\] base = "data/rig/nowhere.toml": no such rig file (not data/rig/nowhere.toml, not .*/share/ipamacs/data/rig/nowhere.toml in the ipamacs data)' bad.txt ||
  { cat bad.txt; fail "bad base"; }
cat bad.txt
echo OK
