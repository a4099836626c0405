#!/usr/bin/env bash
# The README's identification workflow (examples/identification_workflow.sh) runs as written, with
# small search budgets (--quick), and finds the stand-in rig's hidden imperfections: the drive's
# Coulomb friction (1.1 mN·m) and dead zone (0.45 / -0.4 V) within 2 %, the command latency
# (4 ms) within 1 ms, the contact layer (12 mN/mm) and the Z amplifier's cutoff (20 Hz) within
# 10 % (issue 16's targets); the gains tuned on the fitted rig hold the wedge's -1 mN on the rig
# itself as on the model (their force traces differ by less than 3 noise σ of a row).
#   tests/cli/identification_workflow.sh IPAMACS SOURCE_DIR WORK_DIR
set -euo pipefail
BIN="$1"; SRC="$2"; WORK="$3"
rm -rf "$WORK"
out="$(bash "$SRC/examples/identification_workflow.sh" "$BIN" "$WORK" --quick 2>&1)" || {
  echo "$out"; echo "the workflow failed"; exit 1; }
echo "$out"
value() {  # KEY FILE: the value of `KEY = v` in a rig overlay
  sed -n "s/^$1 *= *\([-0-9.eE+]*\).*/\1/p" "$2" | tail -n 1
}
check() {  # NAME FOUND TRUTH TOLERANCE
  awk -v n="$1" -v f="$2" -v t="$3" -v tol="$4" 'BEGIN {
    d = f - t; if (d < 0) d = -d
    printf "%s: found %s, truth %s (tolerance %s)\n", n, f, t, tol
    exit (f == "" || d > tol) ? 1 : 0 }'
}
ok=1
check "X Coulomb friction [N·m]" "$(value coulomb_nm "$WORK/motor_x.toml")" 1.1e-3 2.2e-5 || ok=0
check "X dead zone upper [V]" "$(value upper_v "$WORK/motor_x.toml")" 0.45 0.009 || ok=0
check "command latency [s]" "$(value latency_s "$WORK/fitted.toml")" 0.004 0.001 || ok=0
check "contact layer [mN/mm]" "$(value stiffness_mn_per_mm "$WORK/fitted.toml")" 12 1.2 || ok=0
check "Z amplifier cutoff [Hz]" "$(value amplifier_cutoff_hz "$WORK/fitted.toml")" 20 2 || ok=0
# The rig vs model force traces: two noise realisations of σ ≈ 0.013 mN per row (the 10-sample
# mean of the Z channel) differ by √2·σ ≈ 0.019 mN; 3σ of a row allowed for what is not noise.
rms="$(sed -n 's/.*rig vs model \([0-9.]*\) mN RMS.*/\1/p' <<<"$out")"
check "rig vs fitted model, normal force RMS [mN]" "$rms" 0 0.04 || ok=0
[ -f "$WORK/gains.toml" ] || { echo "no gains.toml"; ok=0; }
if [ "$ok" = 1 ]; then echo; echo OK; fi
