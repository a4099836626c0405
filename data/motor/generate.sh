#!/usr/bin/env bash
# The motor-fit data set (issue: "sine-response logs at 0.1, 1, 5 and 20 Hz from the
# reference rig with known parameters"): four 10 s open-loop voltage sines on the X
# stage of data/motor/truth.toml, logged at 1 kHz with the encoder's quantisation
# (0.125 µm), 10 mV rms amplifier noise and three encoder glitches per log.
#   data/motor/generate.sh [IPAMACS_BINARY] [OUT_DIR]      (defaults: build/release, .)
# then fit them (start values: data/rig/reference.toml):
#   ipamacs fit motor OUT_DIR/sine_*.tsv --axis x --out fitted.toml --plot fit.png
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
BIN="${1:-$HERE/../../build/release/app/ipamacs}"
OUT="${2:-.}"
mkdir -p "$OUT"
seed=1
#        frequency [Hz]  amplitude [V]
for spec in "0.1 2" "1 6" "5 8" "20 12"; do
  set -- $spec
  "$BIN" simulate open-loop --axis x --rig "$HERE/truth.toml" --duration 10 --rate 1000 \
    --voltage "$2*sin(2*pi*$1*t)" --voltage-noise 0.01 --glitches 3 --seed $seed \
    --log "$OUT/sine_$1hz.tsv" | sed -n '1,3p'
  seed=$((seed + 1))
done
