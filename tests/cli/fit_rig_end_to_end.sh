#!/usr/bin/env bash
# `ipamacs fit rig` end to end: logs of `ipamacs run` on a truth rig (a soft wedge, 10 mN/mm,
# seed 5), fitted from a start rig at 5 mN/mm (fit seed: its 1 + 1000); the overlay it writes
# is a rig file `ipamacs check` accepts; an unknown key is refused with exit status 1 and
# writes nothing; a key the runs do not see gives exit status 5 and nothing written, --force
# writes it.
#   tests/cli/fit_rig_end_to_end.sh IPAMACS SOURCE_DIR WORK_DIR
set -euo pipefail
IPAMACS="$1"; SRC="$2"; WORK="$3"
rm -rf "$WORK"; mkdir -p "$WORK"; cd "$WORK"
rig() {  # NAME STIFFNESS SEED
  printf '[rig]\nbase = "%s/data/rig/wedge.toml"\nseed = %s\n[environment]\nsurface_z0_mm = -0.05\ncontact_stiffness_mn_per_mm = %s\n' \
    "$SRC" "$3" "$2" > "$1"
}
rig truth.toml 10.0 5
rig start.toml 5.0 1
printf 'dt=1000: fx(t)=0, fy(t)=0, fz(t)=F(-0.2), videoRate=0;\ndt=1500: fx(t)=0, fy(t)=0, fz(t)=F(-1), videoRate=0;\n' > step.txt
printf 'dt=1000: fx(t)=0, fy(t)=0, fz(t)=F(-1), videoRate=0;\ndt=1000: fx(t)=5*t, fy(t)=0, fz(t)=F(-1), videoRate=0;\n' > slide.txt
"$IPAMACS" run step.txt --rig truth.toml --log step.tsv --log-header > /dev/null
"$IPAMACS" run slide.txt --rig truth.toml --log slide.tsv > /dev/null
"$IPAMACS" fit rig --run step.txt=step.tsv --run slide.txt=slide.tsv --rig start.toml \
  --free environment.contact_stiffness_mn_per_mm --out fitted.toml 2> progress.txt | tee fit.txt
grep -q 'noise seed 1001' fit.txt
# The stiffness sets Z at 1 mN by 0.1 mm against ~3 µm of Z noise: within 2 % (the library
# test says why).
k=$(sed -n 's/^contact_stiffness_mn_per_mm = //p' fitted.toml)
awk -v k="$k" 'BEGIN { exit !(k > 9.8 && k < 10.2) }' || { echo "stiffness $k"; exit 1; }
grep -q '^base = "start.toml"$' fitted.toml
"$IPAMACS" check step.txt --rig fitted.toml > /dev/null
# The fitted file carries the fit's uncertainty, and tune draws plant variants from it.
grep -q '^\[fit\]$' fitted.toml
grep -q '^keys = \["environment.contact_stiffness_mn_per_mm"\]$' fitted.toml
"$IPAMACS" tune --task step.txt --rig fitted.toml --variants 3 --variants-from fitted.toml \
  --seeds 1 --global-evals 2 --local-evals 0 2> /dev/null > tune.txt
grep -q '3 plant variants, combined by mean' tune.txt
grep -q 'v3 .*environment.contact_stiffness_mn_per_mm = ' tune.txt
set +e
"$IPAMACS" fit rig --run step.txt=step.tsv --rig start.toml --free environment.stiffness \
  --out refused.toml > /dev/null 2> refused.txt
status=$?
set -e
[ "$status" -eq 1 ] && [ ! -e refused.toml ] || { echo "unknown key: status $status"; exit 1; }
grep -q 'environment.contact_stiffness_mn_per_mm' refused.txt
set +e
"$IPAMACS" fit rig --run step.txt=step.tsv --rig start.toml \
  --free axes.y.friction.viscous_nm_s_per_rad --global-evaluations 5 --local-evaluations 0 \
  --out poor.toml > poor.txt 2>&1
status=$?
set -e
[ "$status" -eq 5 ] && [ ! -e poor.toml ] || { echo "unseen key: status $status"; exit 1; }
grep -q 'singular' poor.txt
grep -q 'REFUSED: ' poor.txt
grep -q 'nothing written. --force writes it anyway' poor.txt
# --force: written, the reasons as warnings, status 0.
"$IPAMACS" fit rig --run step.txt=step.tsv --rig start.toml \
  --free axes.y.friction.viscous_nm_s_per_rad --global-evaluations 5 --local-evaluations 0 \
  --force --out forced.toml > forced.txt 2>&1
[ -f forced.toml ] && grep -q 'WARNING (--force): ' forced.txt || { cat forced.txt; exit 1; }
echo OK
