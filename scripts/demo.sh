#!/usr/bin/env bash
# Quick start, command 1: installs, builds, and runs the main job on the simulated
# rig: the published force-feedback test on a 5° wedge (docs/protocols.md#wedge) through the
# control program at 50 Hz; writes the 9-column log and a plot under out/.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
mkdir -p "$ROOT/build" "$ROOT/out"
bash "$ROOT/scripts/build.sh" Release > "$ROOT/build/demo-build.log" 2>&1 \
  || { tail -50 "$ROOT/build/demo-build.log"; exit 1; }
"$ROOT/build/release/app/ipamacs" run "$ROOT/data/patterns/wedge_force_feedback.txt" \
  --rig "$ROOT/data/rig/wedge.toml" --log "$ROOT/out/wedge.tsv" --log-header \
  --plot "$ROOT/out/wedge.png"
