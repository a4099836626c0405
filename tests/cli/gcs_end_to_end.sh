#!/usr/bin/env bash
# End to end through the CLI on the GCS path: `ipamacs emulate gcs` in its own process,
# `ipamacs run` of the sawtooth at 50 Hz against it over loopback TCP, compared with the
# in-process simulated rig (tracking R² within 0.02), also with the force channels and camera
# trigger on the comedi software board; then, during a run, a second run on the same controller
# (refused, naming the first) and SIGINT (twice):
# non-zero exit, a complete log, and the emulator reports every axis halted.
#   tests/cli/gcs_end_to_end.sh IPAMACS SOURCE_DIR WORK_DIR
set -euo pipefail
IPAMACS="$1"; SRC="$2"; WORK="$3"
mkdir -p "$WORK"; cd "$WORK"
rm -f emu.out gcs.tsv sim.tsv daq.tsv daq.out int.tsv int.out second.tsv second.out gcs_e2e.toml \
  gcs_daq_e2e.toml

RUN=""
fail() {
  echo "FAIL: $*"
  [ -n "$RUN" ] && kill -INT "$RUN" 2>/dev/null || true
  [ -f emu.out ] && { echo "--- emulator:"; cat emu.out; }
  exit 1
}

"$IPAMACS" emulate gcs --listen 127.0.0.1:0 --ready > emu.out 2>&1 &
EMU=$!
trap 'kill $EMU 2>/dev/null || true' EXIT
port=""
for _ in $(seq 100); do
  port=$(sed -n 's/.*listening on tcp 127\.0\.0\.1:\([0-9]*\).*/\1/p' emu.out)
  [ -n "$port" ] && break
  sleep 0.05
done
[ -n "$port" ] || fail "the emulator did not say where it listens"

cat > gcs_e2e.toml <<EOF
[rig]
base = "$SRC/data/rig/reference.toml"
EOF
for a in x y z; do
  id=$(( $(expr index xyz $a) ))
  cat >> gcs_e2e.toml <<EOF
[axes.$a]
backend = "gcs"
[axes.$a.gcs]
address = "127.0.0.1:$port"
axis = "$id"
stage = "IPAMACS-REF-$(echo $a | tr a-z A-Z)"
EOF
done

# R² of logged X against the ideal sawtooth (0 → 0.5 mm → 0 …, reversing every second).
r2() {
  awk '{ t = $1; leg = int(t); u = t - leg; ideal = (leg % 2 == 0) ? 0.5 * u : 0.5 - 0.5 * u;
         x[NR] = $3; i[NR] = ideal; s += $3 }
       END { m = s / NR; for (k = 1; k <= NR; ++k) { e += (x[k] - i[k])^2; v += (x[k] - m)^2 }
             printf "%.6f", 1 - e / v }' "$1"
}

"$IPAMACS" run "$SRC/data/patterns/sawtooth.txt" --rig gcs_e2e.toml --freq 50 --log gcs.tsv \
  || fail "the run on the emulator failed"
"$IPAMACS" run "$SRC/data/patterns/sawtooth.txt" --freq 50 --seed 1 --log sim.tsv > /dev/null
[ "$(wc -l < gcs.tsv)" -eq 450 ] || fail "gcs.tsv has $(wc -l < gcs.tsv) rows, expected 450"
r_gcs=$(r2 gcs.tsv); r_sim=$(r2 sim.tsv)
echo "tracking R²: GCS emulator $r_gcs, simulated rig $r_sim"
awk -v a="$r_gcs" -v b="$r_sim" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 0.02 && b >= 0.99) }' \
  || fail "R² differ by more than 0.02"

# The same run with the force channels and the camera trigger on the comedi software board.
cat > gcs_daq_e2e.toml <<EOF
[rig]
base = "$WORK/gcs_e2e.toml"
[daq]
backend = "comedi"
device = "double:ni-6035e"
EOF
# (--zero: back to 0 first; the first run left X at 0.5 mm)
"$IPAMACS" run "$SRC/data/patterns/sawtooth.txt" --rig gcs_daq_e2e.toml --freq 50 --zero 0,0,0 \
  --log daq.tsv > daq.out \
  || { cat daq.out; fail "the run on the emulator + software board failed"; }
grep -q "force and camera on double:ni-6035e" daq.out || fail "the board was not used"
[ "$(wc -l < daq.tsv)" -eq 450 ] || fail "daq.tsv has $(wc -l < daq.tsv) rows, expected 450"
awk 'NF != 9 { exit 1 }' daq.tsv || fail "a daq.tsv row without its 9 columns"
r_daq=$(r2 daq.tsv)
echo "tracking R² with the DAQ on the software board: $r_daq"
awk -v a="$r_daq" -v b="$r_sim" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 0.02) }' \
  || fail "R² (board) differs by more than 0.02"

# Ctrl-C twice during a run.
"$IPAMACS" run "$SRC/data/patterns/sawtooth.txt" --rig gcs_e2e.toml --log int.tsv > int.out 2>&1 &
RUN=$!
for _ in $(seq 200); do  # until about 1.5 s of the 9 s have been logged
  [ -f int.tsv ] && [ "$(wc -l < int.tsv)" -ge 75 ] && break
  kill -0 $RUN 2>/dev/null || break
  sleep 0.05
done
# Meanwhile a second ipamacs on the same controller is refused, naming the first; nothing moves.
rc2=0; "$IPAMACS" run "$SRC/data/patterns/sawtooth.txt" --rig gcs_e2e.toml --log second.tsv \
  > second.out 2>&1 || rc2=$?
[ "$rc2" -ne 0 ] || fail "a second run on the same controller was let through"
grep -q "127\.0\.0\.1:$port: the controller is in use by another ipamacs (pid $RUN: " second.out \
  || { cat second.out; fail "the second run does not name the first"; }
[ ! -s second.tsv ] || fail "the refused second run wrote a log"
kill -INT $RUN || { cat int.out; fail "the run ended before it was interrupted"; }
sleep 0.01; kill -INT $RUN || true
rc=0; wait $RUN || rc=$?
cat int.out
[ "$rc" -ne 0 ] || fail "an interrupted run must exit non-zero"
grep -q "stopped:   interrupted (SIGINT)" int.out || fail "no stop report"
rows=$(sed -n 's/.*log: *\([0-9]*\) rows.*/\1/p' int.out)
[ -n "$rows" ] && [ "$(wc -l < int.tsv)" -eq "$rows" ] || fail "log rows: file $(wc -l < int.tsv), report '$rows'"
[ "$rows" -gt 50 ] && [ "$rows" -lt 450 ] || fail "$rows rows: the run did not stop midway"
awk 'NF != 9 { exit 1 }' int.tsv || fail "a log row without its 9 columns"
sleep 0.5
kill -INT $EMU; wait $EMU || true
trap - EXIT
cat emu.out
[ "$(grep -c ': halted, position' emu.out)" -eq 3 ] || fail "the emulator does not report all axes halted"
echo "OK"
