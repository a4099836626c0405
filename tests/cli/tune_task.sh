#!/usr/bin/env bash
# `ipamacs tune --task` end to end: the slide task on the twin's wedge setup with plant
# variants (a small budget: the command's plumbing, not the optimum), its gains file read back
# by `run --gains`; a pattern-file task; refusals (status 1, nothing written).
#   tests/cli/tune_task.sh IPAMACS SOURCE_DIR WORK_DIR
set -euo pipefail
IPAMACS="$1"; SRC="$2"; WORK="$3"
rm -rf "$WORK"; mkdir -p "$WORK"; cd "$WORK"
printf 'command_path.latency_s = [0.0113, 0.0210]\n[environment]\ncontact_stiffness_mn_per_mm = [700, 1300]\n' > ranges.toml
"$IPAMACS" tune --task slide --rig "$SRC/data/rig/published.toml" \
  --calib "$SRC/data/calibration/published_needle.calib" --forces 1 --seeds 1 \
  --variants 3 --variant-ranges ranges.toml --robust worst --max-overshoot 20 \
  --global-evals 6 --local-evals 0 --out slide.toml 2> progress.txt | tee tune.txt
grep -q 'task slide 1 mN at 5 mm/s over 1 seed × 3 variants' tune.txt
grep -q '3 plant variants, combined by worst' tune.txt
grep -q 'v3 .*command_path.latency_s = ' tune.txt
grep -q 'offset .* (up ' tune.txt
grep -q '^# .*task slide 1 mN at 5 mm/s, 3 variants (worst)' slide.toml
# A rig file with its stages on GCS controllers (the twin behind the emulator): the simulated
# host reads their profile as the hardware host does, through the replica of the commands sent
# (hw/gcs/sent_replica_axis.h); nothing is connected.
"$IPAMACS" tune --task slide --rig "$SRC/data/rig/emulator_wedge.toml" \
  --calib "$SRC/data/calibration/published_needle.calib" --forces 1 --seeds 1 \
  --global-evals 2 --local-evals 0 --out gcs.toml 2> gcs_notes.txt > gcs.txt
grep -q 'puts axes XYZ on GCS controllers' gcs_notes.txt || { cat gcs_notes.txt; exit 1; }
if grep -q 'GCS controllers' progress.txt; then echo "published.toml has no GCS axes"; exit 1; fi
printf 'dt=2000: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=0;\n' > still.txt
"$IPAMACS" check still.txt --rig "$SRC/data/rig/wedge.toml" --gains slide.toml > /dev/null
printf 'dt=3000: fx(t)=0, fy(t)=0, fz(t)=F(-0.5), videoRate=0;\ndt=2000: fx(t)=1*t, fy(t)=0, fz(t)=F(-0.5), videoRate=0;\n' > mine.txt
"$IPAMACS" tune --task mine.txt --rig "$SRC/data/rig/wedge.toml" --seeds 1 --global-evals 4 \
  --local-evals 0 2> /dev/null | grep -q 'tuned  *mine.txt .*offset'
set +e
"$IPAMACS" tune --task slide --variants 2 --out refused.toml > /dev/null 2> refused.txt
s1=$?
"$IPAMACS" tune --task slide --variants 2 --variant-ranges ranges.toml --robust cvar:2 \
  --out refused.toml > /dev/null 2> refused2.txt
s2=$?
set -e
[ "$s1" -eq 1 ] && [ ! -e refused.toml ] || { echo "--variants alone: status $s1"; exit 1; }
grep -q -- '--variant-ranges' refused.txt
[ "$s2" -eq 1 ] && [ ! -e refused.toml ] || { echo "cvar:2: status $s2"; exit 1; }
grep -q 'cvar:ALPHA with 0 < ALPHA' refused2.txt
echo OK
