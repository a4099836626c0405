#!/usr/bin/env bash
# `ipamacs validate` on the hardware path (data/rig/emulator_wedge.toml): the twin's prediction
# against the twin behind the GCS emulator and the software DAQ board — consistent, also a
# second time, when the first run left Z pressing on the wedge (validate moves the axes to the
# zero first); against the same emulated stages with the wedge 0.7 mm further down than the
# twin has it (a specimen mounted elsewhere) — inconsistent, exit status 5. (The emulator of
# the reference rig's stages, which differ from the twin's by the 16 ms latency alone, is
# consistent: less than the one period the verdict allows in the time to reach.)
#   tests/cli/validate_emulator.sh IPAMACS SOURCE_DIR WORK_DIR
set -euo pipefail
IPAMACS="$1"; SRC="$2"; WORK="$3"
rm -rf "$WORK"; mkdir -p "$WORK"; cd "$WORK"
fail() { echo "FAIL: $*"; exit 1; }
EMU=""
trap '[ -n "$EMU" ] && kill $EMU 2>/dev/null || true' EXIT

# An emulator of the stages of $1 on an ephemeral port; writes emu.toml pointing at it, over the
# hardware rig file $2 (default data/rig/emulator_wedge.toml).
start_emulator() {
  [ -n "$EMU" ] && { kill -INT $EMU; wait $EMU || true; }
  "$IPAMACS" emulate gcs --rig "$1" --listen 127.0.0.1:0 --ready > emu.out 2>&1 &
  EMU=$!
  local port=""
  for _ in $(seq 100); do
    port=$(sed -n 's/.*listening on tcp 127\.0\.0\.1:\([0-9]*\).*/\1/p' emu.out)
    [ -n "$port" ] && break
    sleep 0.05
  done
  [ -n "$port" ] || fail "the emulator did not say where it listens"
  printf '[rig]\nbase = "%s"\n' "${2:-$SRC/data/rig/emulator_wedge.toml}" > emu.toml
  for a in x y z; do printf '[axes.%s.gcs]\naddress = "127.0.0.1:%s"\n' $a "$port" >> emu.toml; done
}

# Approach and hold 1 mN for 3 s, slide 1 s up and 1 s down the wedge at 1 mm/s.
cat > short_wedge.txt <<'P'
dt=3000: fx(t)=0, fy(t)=0, fz(t)=F(-1), videoRate=0;
dt=1000: fx(t)=1*t, fy(t)=0, fz(t)=F(-1), videoRate=0;
dt=1000: fx(t)=-1*t, fy(t)=0, fz(t)=F(-1), videoRate=0;
P
VALIDATE=(validate short_wedge.txt --twin "$SRC/data/rig/emulator_wedge.toml" --rig emu.toml
          --calib "$SRC/data/calibration/published_needle.calib" --seeds 4)

start_emulator "$SRC/data/rig/published.toml"
grep -q 'command path: MOV and HLT act 16.1' emu.out || fail "the emulator has not the twin's latency"
"$IPAMACS" "${VALIDATE[@]}" --out first > first.txt 2>&1 || { cat first.txt; fail "first: $?"; }
grep -q 'GCS controller' first.txt
# The twin's host sees the GCS axes as the rig's host does: through the replica of the commands
# sent (hw/gcs/sent_replica_axis.h), not the simulated card's lagging profile.
grep -q "its host sees the GCS axes' command replica" first.txt ||
  { cat first.txt; fail "the twin's host does not see the GCS replica"; }
[ "$(grep -c '| consistent |' first.txt)" -eq 5 ] || { cat first.txt; fail "first: not all consistent"; }
# Z now presses on the wedge: the second run starts from the zero all the same.
"$IPAMACS" "${VALIDATE[@]}" --out second > second.txt 2>&1 || { cat second.txt; fail "second: $?"; }
[ "$(grep -c '| consistent |' second.txt)" -eq 5 ] || { cat second.txt; fail "second: not all consistent"; }

# A stop (SIGINT) while the twin predicts — the rig already configured, its signal handler on —
# ends validate at once with 128 + 2 and says nothing moved; the run never starts. (64 seeds of
# a 60 s pattern keep the prediction busy for seconds after the "configured" line.)
printf 'dt=60000: fx(t)=0, fy(t)=0, fz(t)=F(-1), videoRate=0;\n' > long_hold.txt
"$IPAMACS" validate long_hold.txt --twin "$SRC/data/rig/emulator_wedge.toml" --rig emu.toml \
  --calib "$SRC/data/calibration/published_needle.calib" --seeds 64 --out stopped \
  > stopped.txt 2>&1 &
VAL=$!
for _ in $(seq 400); do grep -q 'configured (' stopped.txt && break; sleep 0.05; done
grep -q 'configured (' stopped.txt || { kill $VAL; cat stopped.txt; fail "validate did not configure"; }
kill -INT $VAL
set +e
wait $VAL
s=$?
set -e
[ "$s" -eq 130 ] || { cat stopped.txt; fail "stopped while predicting: status $s, expected 130"; }
grep -q "stopped during the twin's prediction; nothing was moved" stopped.txt ||
  { cat stopped.txt; fail "no stop message"; }
[ ! -e stopped/measured.tsv ] || fail "stopped while predicting, yet a measured log exists"

# The host told the command path's 16 ms (--command-latency) and the approach's laws on: the GCS
# axes' profile replica lets each command act when sent, so it already is the state L ahead and
# the control program must not replay the commands in flight on top of it (hw/interfaces.h,
# profile_is_sent_replica); before, the sliding offset came out 5.2 % against the twin's 4.3 %.
# (Checked also under a 2-core `yes` load: the braking curve's lead is taken from the replica,
# not from the encoder, whose reading's delay jitters on the wall clock and moved the reach.)
cat > approach.toml <<'G'
version = 2
[z]
g = 0.257
ti = 7.76
td = 0.0109
anti_windup = true
setpoint_weight = 0.94
derivative_on_measurement = true
integral_band = 0.53
braking_curve = true
braking_margin = 0.15
braking_band = 0.79
G
for gains in "" "--gains approach.toml"; do
  # shellcheck disable=SC2086
  "$IPAMACS" "${VALIDATE[@]}" --command-latency 0.016118781 $gains --out latency > latency.txt 2>&1 ||
    { cat latency.txt; fail "with --command-latency ${gains}: $?"; }
  [ "$(grep -c '| consistent |' latency.txt)" -eq 5 ] ||
    { cat latency.txt; fail "with --command-latency ${gains}: not all consistent"; }
done
# The approach's laws ran: the measured overshoot well below the published gains' ~50 % here
# (the laws' margin is 15 % of the true force; the logged force's noise adds up to ~10 points to
# a measured peak, hence 30).
awk -F'|' '$2 ~ /overshoot_pct/ { exit !($5 + 0 < 30) }' latency.txt ||
  { cat latency.txt; fail "the braking curve did not hold the overshoot"; }

# The second twin (data/rig/published_amplifier.toml: a 5.7 Hz bridge amplifier, 96 mm/s² in force
# mode) on the same hardware path. Before the twin's host saw the GCS replica, its host corrected
# from the card's lagging profile, the emulated stages ran 8–17 µm behind the twin's in the
# approach, and this loop (53 % overshoot) came out inconsistent: RMS 24.7 against 24.15 ± 0.28 %.
sed "s|^base = \"published.toml\"|base = \"$SRC/data/rig/published_amplifier.toml\"|" \
  "$SRC/data/rig/emulator_wedge.toml" > amplifier_wedge.toml
start_emulator "$SRC/data/rig/published_amplifier.toml" "$WORK/amplifier_wedge.toml"
"$IPAMACS" validate short_wedge.txt --twin amplifier_wedge.toml --rig emu.toml \
  --calib "$SRC/data/calibration/published_amplifier_needle.calib" --seeds 4 --out amplifier \
  > amplifier.txt 2>&1 || { cat amplifier.txt; fail "amplifier twin: $?"; }
[ "$(grep -c '| consistent |' amplifier.txt)" -eq 5 ] ||
  { cat amplifier.txt; fail "amplifier twin: not all consistent"; }

start_emulator "$SRC/data/rig/published.toml"
printf '[setups.wedge.environment]\nsurface_z0_mm = -2.6\n' >> emu.toml
set +e
"$IPAMACS" "${VALIDATE[@]}" --out other > other.txt 2>&1
s=$?
set -e
[ "$s" -eq 5 ] || { cat other.txt; fail "another plant: status $s, expected 5"; }
grep -q '| reach_s .* inconsistent |' other.txt || { cat other.txt; fail "reach not inconsistent"; }
cat first.txt | sed -n '/| metric/,$p'
echo OK
