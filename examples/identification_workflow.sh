#!/usr/bin/env bash
# The identification workflow end to end (README "Identify the rig, then tune on it",
# docs/protocols.md#rig-fit): log on the rig, fit the motors, calibrate the sensor, fit the
# closed loop's imperfections, tune the force controller on the fitted rig, and check the
# gains on the rig itself.
#
# "The rig" is a simulated stand-in here (lab.toml: the reference rig with imperfections the
# workflow does not know: other drive friction and dead zone, a 4 ms command latency, a
# 20 Hz amplifier on Z, noise seed 7; on the wedge a 12 mN/mm contact layer). On a real rig, lab.toml is
# your rig file (backend = "gcs" or "analog", [daq]) and every `ipamacs run --rig lab…` below
# logs the real stages; nothing else changes.
#
#   examples/identification_workflow.sh [IPAMACS_BINARY] [OUT_DIR] [--quick]
#   (defaults: build/release/app/ipamacs, out/workflow; --quick: small search budgets, as the
#   test tests/cli/identification_workflow runs it)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="$(realpath "${1:-$ROOT/build/release/app/ipamacs}")"
OUT="${2:-out/workflow}"
QUICK="${3:-}"
mkdir -p "$OUT"
cd "$OUT"
say() { printf '\n== %s\n' "$*"; }
TUNE_BUDGET=(--global-evals 60 --local-evals 40 --seeds 3)
FIT_BUDGET=()
if [ "$QUICK" = "--quick" ]; then
  TUNE_BUDGET=(--global-evals 12 --local-evals 8 --seeds 1)
  FIT_BUDGET=(--global-evaluations 30 --local-evaluations 40 --replicates 2)
fi

# The rig, and the same rig in each protocol's environment (as data/rig/{weight,probe,wedge}.toml
# are on the reference rig).
cat > lab.toml <<EOF
[rig]
base = "$ROOT/data/rig/reference.toml"
name = "lab"
seed = 7
[friction]
coulomb_nm = 1.1e-3
static_nm = 1.4e-3
[dead_zone]
upper_v = 0.45
lower_v = -0.4
[command_path]
latency_s = 0.004
[sensor.z]
amplifier_cutoff_hz = 20.0
EOF
for m in 43 51 66 100 168; do
  printf '[rig]\nbase = "lab.toml"\n[environment]\nkind = "weight"\nweight_mass_mg = %s\nweight_pickup_z_mm = 0.5\n' \
    "$m" > "lab_w$m.toml"
done
printf '[rig]\nbase = "lab.toml"\n[environment]\nkind = "probe"\nprobe_z_mm = -0.5\n' > lab_probe.toml
# The wedge setup: a needle with an epoxy sphere on the transducer, a 12 mN/mm layer in series.
printf '[rig]\nbase = "lab.toml"\n[environment]\nkind = "wedge"\nsurface_z0_mm = -0.05\n[contact_layer]\nenabled = true\nstiffness_mn_per_mm = 12.0\n' \
  > lab_wedge.toml

say "1. Open-loop sine responses on X and Z, then fit motor (Ceres) — on hardware: the card's trace"
for axis in x z; do
  for spec in "1 6" "5 8" "20 12"; do
    set -- $spec
    "$BIN" simulate open-loop --axis "$axis" --rig lab.toml --duration 4 --rate 1000 \
      --voltage "$2*sin(2*pi*$1*t)" --seed "$1" --log "sine_${axis}_$1hz.tsv" > /dev/null
  done
done
# Backlash is not freed: this lab's stages have none, and a fit with it free puts it at its
# bound 0, which fit motor refuses (status 5, "sits at a bound": fix it instead of fitting).
"$BIN" fit motor sine_x_*.tsv --axis x --rig "$ROOT/data/rig/reference.toml" \
  --free viscous,coulomb,deadzone --out motor_x.toml
"$BIN" fit motor sine_z_*.tsv --axis z --rig motor_x.toml --free viscous,coulomb,deadzone \
  --out motor.toml

say "2. Calibrate the sensor: five weights and the spring run"
for m in 43 51 66 100 168; do
  "$BIN" run "$ROOT/data/patterns/calibration_weight.txt" --rig "lab_w$m.toml" --seed "$m" \
    --log "w$m.tsv" --log-header > /dev/null
done
"$BIN" run "$ROOT/data/patterns/calibration_spring.txt" --rig lab_probe.toml --log spring.tsv \
  --log-header > /dev/null
"$BIN" calibrate --weight 43mg=w43.tsv --weight 51mg=w51.tsv --weight 66mg=w66.tsv \
  --weight 100mg=w100.tsv --weight 168mg=w168.tsv --spring spring.tsv --probe-stiffness 500 \
  --out sensor.calib | sed -n '1,4p'

say "3. Closed-loop runs on the wedge (force step, slide, sine), then fit rig (NLopt)"
cat > step.txt <<'EOF'
dt=1000: fx(t)=0, fy(t)=0, fz(t)=F(-0.2), videoRate=0;
dt=1500: fx(t)=0, fy(t)=0, fz(t)=F(-1), videoRate=0;
EOF
cat > slide.txt <<'EOF'
dt=1000: fx(t)=0, fy(t)=0, fz(t)=F(-1), videoRate=0;
dt=1000: fx(t)=5*t, fy(t)=0, fz(t)=F(-1), videoRate=0;
EOF
cat > sine.txt <<'EOF'
dt=500: fx(t)=0, fy(t)=0, fz(t)=-0.28*t, videoRate=0;
dt=2000: fx(t)=0.3*sin(2*pi*1*t), fy(t)=0, fz(t)=-0.05*sin(2*pi*8*t), videoRate=0;
EOF
for p in step slide sine; do
  "$BIN" run "$p.txt" --rig lab_wedge.toml --calib sensor.calib --log "$p.tsv" > /dev/null
done
# The start: the fitted motors, the protocol's wedge, a layer of unknown stiffness, an
# amplifier of unknown cutoff.
printf '[rig]\nbase = "motor.toml"\n[environment]\nkind = "wedge"\nsurface_z0_mm = -0.05\n[contact_layer]\nenabled = true\nstiffness_mn_per_mm = 30.0\n[sensor.z]\namplifier_cutoff_hz = 60.0\n' \
  > start.toml
status=0
"$BIN" fit rig --run step.txt=step.tsv --run slide.txt=slide.tsv --run sine.txt=sine.tsv \
  --rig start.toml --calib sensor.calib "${FIT_BUDGET[@]}" \
  --free command_path.latency_s=0:0.02,contact_layer.stiffness_mn_per_mm=1:100,sensor.z.amplifier_cutoff_hz=2:200 \
  --out fitted.toml || status=$?
if [ "$status" -ne 0 ] && [ "$status" -ne 5 ]; then exit "$status"; fi  # 5: poor, files written

say "4. Tune G/Ti/Td on the fitted rig (NLopt), then run the gains on the rig itself"
"$BIN" tune --rig fitted.toml --calib sensor.calib "${TUNE_BUDGET[@]}" --out gains.toml | tail -n 4
printf '[rig]\nbase = "lab_wedge.toml"\n[environment]\nsurface_z0_mm = -7.0\n' > lab_wedge7.toml
printf '[rig]\nbase = "fitted.toml"\n[environment]\nsurface_z0_mm = -7.0\n' > fitted_wedge7.toml
for rig in lab_wedge7 fitted_wedge7; do
  "$BIN" run "$ROOT/data/patterns/wedge_force_feedback.txt" --rig "$rig.toml" --calib sensor.calib \
    --gains gains.toml --log "wedge_$rig.tsv" > /dev/null
done
# The tuned gains on the rig and on its fitted model: the normal force (column 7) while
# standing and sliding (2–11 s), its RMS deviation from the -1 mN reference, and how far the
# two runs' force traces differ row by row.
paste wedge_lab_wedge7.tsv wedge_fitted_wedge7.tsv | awk '
  $1 >= 2 && $1 < 11 { n++; a += ($7 + 1)^2; b += ($16 + 1)^2; d += ($7 - $16)^2 }
  END { printf "  normal force 2-11 s, RMS from -1 mN: rig %.4f mN, fitted model %.4f mN; rig vs model %.4f mN RMS\n",
        sqrt(a / n), sqrt(b / n), sqrt(d / n) }'
say "done: $OUT/fitted.toml (the fitted rig), $OUT/gains.toml (gains tuned on it)"
