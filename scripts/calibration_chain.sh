#!/usr/bin/env bash
# The force-sensor calibration chain on the simulated rig, end to end
# (docs/protocols.md#calibration-runs, docs/protocols.md#sensor-calibration):
#   1. data/patterns/calibration_weight.txt on the weight rig, once per weight (default
#      43 51 66 100 168 mg): a 3-line rig file per mass on top of data/rig/weight.toml,
#      noise seed = the mass in mg so the runs' noise is independent;
#   2. the spring-constant protocol with holds (data/patterns/calibration_spring.txt)
#      on data/rig/probe.toml;
#   3. ipamacs calibrate -> OUT_DIR/sensor.calib (z channel fitted, x copied from
#      data/calibration/reference.calib), the report calibration.md, and a plot if
#      gnuplot is installed;
#   4. data/patterns/wedge_force_feedback.txt on data/rig/wedge.toml with --calib the
#      new file (and, for comparison, with the reference file): force feedback must reach
#      and hold the -1 mN reference.
# Checks: every weight read back within 5 % (the calibration's evaluation table); the
# wedge run reaches -1 mN within 5 % and holds it there at the end (11-12 s), both as the
# new calibration reads it and as the simulated sensor's true U/F (data/rig/reference.toml)
# reads the logged voltage; and that true force is within 2 % of the one the reference
# calibration file gives. Exit status 1 if any check fails.
#
# Usage: scripts/calibration_chain.sh [BUILD_DIR] [OUT_DIR]
#        (defaults build/release and out/calibration; BUILD_DIR holds app/ipamacs)
# Environment: WEIGHTS="43 100 168" uses fewer weights; SPRING_PATTERN another spring
# pattern; PROBE_STIFFNESS the probe's stiffness [mN/mm] the spring constant is corrected
# for (default 500, the simulated probe's contact_stiffness_mn_per_mm; 0 = rigid).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${1:-$ROOT/build/release}"
OUT="${2:-$ROOT/out/calibration}"
IPAMACS="$BUILD/app/ipamacs"
WEIGHTS="${WEIGHTS:-43 51 66 100 168}"
SPRING_PATTERN="${SPRING_PATTERN:-$ROOT/data/patterns/calibration_spring.txt}"
PROBE_STIFFNESS="${PROBE_STIFFNESS:-500}"
if [ ! -x "$IPAMACS" ]; then
  echo "calibration_chain: $IPAMACS not found (build first: bash scripts/build.sh)" >&2
  exit 1
fi
mkdir -p "$OUT"
start=$(date +%s.%N)

echo "== 1. weight runs (data/patterns/calibration_weight.txt)"
weight_args=()
for m in $WEIGHTS; do
  rig="$OUT/weight_${m}mg.toml"
  printf '[rig]\nbase = "%s"\n\n[environment]\nweight_mass_mg = %s\n' \
    "$ROOT/data/rig/weight.toml" "$m" > "$rig"
  "$IPAMACS" run "$ROOT/data/patterns/calibration_weight.txt" --rig "$rig" --seed "$m" \
    --log "$OUT/weight_${m}mg.tsv" --log-header > "$OUT/weight_${m}mg.run.txt"
  echo "  ${m} mg: $(grep -E '^ +patterns:' "$OUT/weight_${m}mg.run.txt" | sed 's/^ *//')"
  weight_args+=(--weight "${m}mg=$OUT/weight_${m}mg.tsv")
done

echo "== 2. spring run ($(basename "$SPRING_PATTERN"))"
"$IPAMACS" run "$SPRING_PATTERN" --rig "$ROOT/data/rig/probe.toml" \
  --log "$OUT/spring.tsv" --log-header > "$OUT/spring.run.txt"
echo "  $(grep -E '^ +patterns:' "$OUT/spring.run.txt" | sed 's/^ *//')"

echo "== 3. calibrate"
plot_args=()
if command -v gnuplot > /dev/null; then plot_args=(--plot "$OUT/calibration.png"); fi
"$IPAMACS" calibrate "${weight_args[@]}" --spring "$OUT/spring.tsv" \
  --probe-stiffness "$PROBE_STIFFNESS" --out "$OUT/sensor.calib" \
  --report "$OUT/calibration.md" "${plot_args[@]}" | tee "$OUT/calibrate.txt"

status=0
worst=$(sed -n 's/.*largest evaluation error \([0-9.]*\) %.*/\1/p' "$OUT/sensor.calib")
if awk -v w="$worst" 'BEGIN { exit !(w <= 5.0) }'; then
  echo "  check: largest evaluation error ${worst} % <= 5 %: ok"
else
  echo "  check: largest evaluation error ${worst} % > 5 %: FAILED"
  status=1
fi

echo "== 4. force feedback on the wedge with the new calibration"
# Figures of a wedge log: the first time the normal force is within 5 % of -1 mN, and
# the mean force over the end of the hold (6-7 s) and of the run (11-12 s), as the run's
# calibration read it and as the simulated sensor's true U/F reads the logged voltage:
# slope·|l_ofs| + offset = 0.0052878·27 + 0.10033 V/mN at Y = 0 (data/rig/reference.toml
# [sensor.z]), zeroed on the voltage in free air before contact (0-0.5 s).
wedge_figures() {  # LOG -> "reach f_hold true_hold f_end true_end"
  awk -F'\t' -v uf=0.2430006 '
    /^#/ { next }
    $1 > 0.01 && $1 <= 0.5 { u0 += $9; n0++ }
    reach == "" && $7 <= -0.95 { reach = $1 }
    $1 >= 6 && $1 < 7 { f1 += $7; v1 += $9; n1++ }
    $1 >= 11 && $1 < 12 { f2 += $7; v2 += $9; n2++ }
    END {
      u0 /= n0
      printf "%s %.4f %.4f %.4f %.4f\n", (reach == "" ? "never" : reach), f1 / n1,
             (v1 / n1 - u0) / uf, f2 / n2, (v2 / n2 - u0) / uf
    }' "$1"
}
for calib in new reference; do
  args=()
  if [ "$calib" = new ]; then args=(--calib "$OUT/sensor.calib"); fi
  "$IPAMACS" run "$ROOT/data/patterns/wedge_force_feedback.txt" --rig "$ROOT/data/rig/wedge.toml" \
    "${args[@]}" --log "$OUT/wedge_$calib.tsv" --log-header > "$OUT/wedge_$calib.run.txt"
  read -r reach hold hold_true end end_true < <(wedge_figures "$OUT/wedge_$calib.tsv")
  printf '  %-9s calibration: first within 5 %% of -1 mN at %s s; 6-7 s %s mN (true %s), 11-12 s %s mN (true %s)\n' \
    "$calib" "$reach" "$hold" "$hold_true" "$end" "$end_true"
  if [ "$calib" = new ]; then new_end_true=$end_true; new_reach=$reach; new_end=$end; fi
  if [ "$calib" = reference ]; then ref_end_true=$end_true; fi
done
if [ "$new_reach" != never ] && awk -v f="$new_end" -v t="$new_end_true" \
  'BEGIN { exit !(f <= -0.95 && f >= -1.05 && t <= -0.95 && t >= -1.05) }'; then
  echo "  check: -1 mN reached, and held at the end within 5 % (read and true force): ok"
else
  echo "  check: -1 mN not reached and held within 5 %: FAILED"
  status=1
fi
if awk -v a="$new_end_true" -v b="$ref_end_true" 'BEGIN { d = a / b - 1; exit !(d <= 0.02 && d >= -0.02) }'; then
  echo "  check: true force with the new calibration within 2 % of that with the reference file: ok"
else
  echo "  check: true force with the new calibration differs by more than 2 % from the reference: FAILED"
  status=1
fi

end=$(date +%s.%N)
echo "== calibration chain: $([ $status -eq 0 ] && echo PASSED || echo FAILED) in $(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.1f", b - a }') s; files in $OUT"
exit $status
