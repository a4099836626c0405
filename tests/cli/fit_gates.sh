#!/usr/bin/env bash
# Fits that refuse to lie (identification/fit_gates.h): each gate of `fit motor` fires on a
# log made to break it — status 5, its reason printed, nothing written — and --force writes
# anyway; a good fit (four sines of the protocol) passes all of them; --validate on a held-out
# log; fit arx's R² gate.
#   tests/cli/fit_gates.sh IPAMACS SOURCE_DIR WORK_DIR
set -euo pipefail
IPAMACS="$1"; SRC="$2"; WORK="$3"
rm -rf "$WORK"; mkdir -p "$WORK"; cd "$WORK"
fail() { echo "FAIL: $*"; exit 1; }
sine() {  # axis voltage duration log [rig]
  "$IPAMACS" simulate open-loop --axis "$1" --voltage "$2" --duration "$3" --log "$4" \
    --rig "${5:-$SRC/data/rig/reference.toml}" > /dev/null
}
# refused GATE_TEXT fit-motor-arguments…: status 5, the reason, no --out written.
refused() {
  local text="$1"; shift
  set +e
  "$IPAMACS" fit motor "$@" --out refused.toml > out.txt 2>&1
  local s=$?
  set -e
  [ "$s" -eq 5 ] || { cat out.txt; fail "expected status 5 for '$text', got $s"; }
  grep -q "REFUSED: .*$text" out.txt || { cat out.txt; fail "no REFUSED line '$text'"; }
  grep -q 'nothing written. --force writes it anyway' out.txt || fail "no summary for '$text'"
  [ ! -e refused.toml ] || fail "'$text' wrote its rig file"
  echo "fires: $text"
}

FOUR="viscous,coulomb,deadzone"
sine x '6*sin(2*pi*2*t)' 2 b.tsv
# The protocol's data set (data/motor/generate.sh: 0.1, 1, 5, 20 Hz at 2 … 12 V, noise and
# glitches): fitted on three, the fourth held out, every gate passes.
bash "$SRC/data/motor/generate.sh" "$IPAMACS" motor > /dev/null
"$IPAMACS" fit motor motor/sine_0.1hz.tsv motor/sine_1hz.tsv motor/sine_20hz.tsv --axis x \
  --validate motor/sine_5hz.tsv --out good.toml > good.txt || { cat good.txt; fail "a good fit was refused"; }
grep -q 'validation: motor/sine_5hz.tsv: R² of the position 0.99' good.txt ||
  grep -q 'validation: motor/sine_5hz.tsv: R² of the position 1.00000' good.txt || { cat good.txt; fail "validate"; }
[ -f good.toml ] || fail "the good fit wrote nothing"

# r2 + travel: the position column in µm.
awk 'BEGIN { OFS = "\t" } /^#/ { print; next } { $3 = $3 * 1000; print }' b.tsv > b_um.tsv
refused 'more than the 25 mm travel of axis x: is the position column in mm' b_um.tsv --axis x --free "$FOUR"
refused 'R² of the position .* is below 0.9' b_um.tsv --axis x --free "$FOUR"
# bound: a stage without Coulomb friction, fitted with it free.
printf '[rig]\nbase = "%s"\n[friction]\ncoulomb_nm = 0\nstatic_nm = 0\n' "$SRC/data/rig/reference.toml" > smooth.toml
sine x '6*sin(2*pi*2*t)' 2 smooth.tsv smooth.toml
refused 'coulomb = .* N·m .* bound of its range' smooth.tsv --axis x --free viscous,coulomb
# correlated: one amplitude cannot tell Coulomb friction from the dead zone.
sine x '6*sin(2*pi*1*t)' 3 one.tsv
refused 'are correlated' one.tsv --axis x --free "$FOUR"
# covariance: nine free parameters from one sine; the standard errors are "n/a", and Ceres'
# own log lines (glog) stay off stderr.
refused 'no covariance: the Jacobian is rank deficient' one.tsv --axis x \
  --free viscous,coulomb,static,deadzone,backlash,resistance,ke,inertia --max-iterations 5
grep -q 'viscous .* n/a  *n/a' out.txt || { cat out.txt; fail "standard errors not n/a"; }
if grep -q 'InitGoogleLogging\|covariance_impl' out.txt; then fail "glog lines on stderr"; fi
# moving: the log cut where the stage is under way.
awk '/^#/ { print; next } $1 >= 0.1 { print }' b.tsv > b_cut.tsv
refused 'b_cut.tsv:[0-9]*: the stage moves at .* mm/s at the start' b_cut.tsv --axis x --free viscous
# axis: a Z log fitted as X.
sine z '6*sin(2*pi*2*t)' 2 z.tsv
refused "z.tsv: the log says it drove axis z ('# axis: z'), the fit is for --axis x" z.tsv b.tsv --axis x --free "$FOUR"
# validate: a held-out log of another stage (more friction) is not predicted.
printf '[rig]\nbase = "%s"\n[dead_zone]\nupper_v = 3\nlower_v = -3\n' "$SRC/data/rig/reference.toml" > sticky.toml
sine x '4*sin(2*pi*1*t)' 2 sticky.tsv sticky.toml
refused 'sticky.tsv: the fitted values predict this held-out log with R²' motor/sine_0.1hz.tsv \
  motor/sine_1hz.tsv motor/sine_20hz.tsv --axis x --validate sticky.tsv

# fit arx: a model of noise does not predict; refused, nothing written; --force writes it.
awk 'BEGIN { srand(3); print "# t u y"; for (i = 0; i < 2000; i++) printf "%d %f %f\n", i, rand(), rand() }' > noise.tsv
set +e
"$IPAMACS" fit arx noise.tsv --input u --output y --out arx.toml > arx.txt 2>&1
s=$?
set -e
[ "$s" -eq 5 ] && [ ! -e arx.toml ] && grep -q 'REFUSED: one-step prediction R² .* is below 0.9' arx.txt ||
  { cat arx.txt; fail "fit arx gate: status $s"; }
"$IPAMACS" fit arx noise.tsv --input u --output y --force --out arx.toml > /dev/null
[ -f arx.toml ] || fail "fit arx --force wrote nothing"
echo "fires: fit arx R²"

# --force: written, the reasons as warnings, status 0.
"$IPAMACS" fit motor one.tsv --axis x --free "$FOUR" --force --out forced.toml > forced.txt
grep -q 'WARNING (--force): .*are correlated' forced.txt
[ -f forced.toml ] || fail "--force wrote nothing"
echo OK
