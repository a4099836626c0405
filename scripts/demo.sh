#!/usr/bin/env bash
# Quick start, command 1: installs, builds, and runs the main job on the simulated
# rig. For now: one Z stage driven open loop by a 1 Hz voltage sine, and one X stage
# making a closed-loop 1 mm move; both write a log under out/ and print a summary.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
mkdir -p "$ROOT/build"
bash "$ROOT/scripts/build.sh" Release > "$ROOT/build/demo-build.log" 2>&1 \
  || { tail -50 "$ROOT/build/demo-build.log"; exit 1; }
BIN="$ROOT/build/release/app/ipamacs"
mkdir -p "$ROOT/out"
"$BIN" simulate open-loop --axis z --voltage '6*sin(2*pi*t)' --duration 5 \
  --log "$ROOT/out/open_loop_z.tsv" --plot "$ROOT/out/open_loop_z.png"
echo
"$BIN" simulate move --axis x --to 1 --velocity 2 --log "$ROOT/out/move_x.tsv" \
  --plot "$ROOT/out/move_x.png"
