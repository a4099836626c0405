#!/usr/bin/env bash
# Self-describing results (docs/file_formats.md#json, #log-metadata): --json of run, fit arx,
# fit motor and tune parse as JSON with their schema, version and command, and hold what the
# text report says; the log of `run --log-header` begins with its metadata lines and the column
# names, the log without it is the bare 9 columns (SPEC); a rerun writes the same bytes;
# fit rig --run LOG takes the pattern the log names.
#   tests/cli/json_results.sh IPAMACS SOURCE_DIR WORK_DIR
set -euo pipefail
IPAMACS="$1"; SRC="$2"; WORK="$3"
rm -rf "$WORK"; mkdir -p "$WORK"; cd "$WORK"
fail() { echo "FAIL: $*"; exit 1; }
"$IPAMACS" run "$SRC/data/patterns/sawtooth.txt" --log saw.tsv --log-header --json run.json > run.txt
"$IPAMACS" run "$SRC/data/patterns/sawtooth.txt" --log saw2.tsv --log-header > /dev/null
"$IPAMACS" run "$SRC/data/patterns/sawtooth.txt" --log bare.tsv > /dev/null
cmp <(sed 's/saw2.tsv/saw.tsv/' saw2.tsv) <(sed 's/ --json run.json//' saw.tsv) || fail "a rerun differs"
head -1 saw.tsv | grep -q '^# ipamacs: ' || fail "no metadata line first"
grep -q '^# pattern_digest: [0-9a-f]\{16\}$' saw.tsv || fail "no pattern digest"
grep -q '^# time_s	camera	x_mm' saw.tsv || fail "no column names"
head -1 bare.tsv | grep -q '^0\.000000	' || fail "the bare log does not start with a row"
# fit rig finds a run's pattern in its log's metadata; a bare log must name it.
printf '[rig]\nbase = "data/rig/wedge.toml"\n[environment]\nsurface_z0_mm = -0.05\n' > st.toml
printf 'dt=1500: fx(t)=0, fy(t)=0, fz(t)=F(-1), videoRate=0;\n' > stp.txt
"$IPAMACS" run stp.txt --rig st.toml --log stp.tsv --log-header > /dev/null
"$IPAMACS" fit rig --run stp.tsv --rig st.toml --free environment.contact_stiffness_mn_per_mm \
  --global-evaluations 4 --local-evaluations 2 > rig_fit.txt
grep -q 'fitting 1 key to 1 run' rig_fit.txt || { cat rig_fit.txt; fail "fit rig --run LOG"; }
if "$IPAMACS" fit rig --run bare.tsv --rig st.toml --free environment.contact_stiffness_mn_per_mm \
  2> bare_run.txt; then fail "a bare log without its pattern was fitted"; fi
grep -q "names its pattern" bare_run.txt || { cat bare_run.txt; fail "bare log message"; }
"$IPAMACS" simulate move --axis x --to 2 --velocity 3 --log mv.tsv > /dev/null
"$IPAMACS" fit arx mv.tsv --input commanded_velocity_mm_s --output commanded_mm --json arx.json > arx.txt
"$IPAMACS" fit motor "$SRC/data/motor/sample_5hz_1s.tsv" --axis x --free coulomb,deadzone,backlash \
  --force --json motor.json > motor.txt
"$IPAMACS" tune --seeds 1 --duration 2 --global-evals 4 --local-evals 0 --json tune.json > tune.txt
"$IPAMACS" experiment wedge-grid --forces 1 --velocities 5 --out wg --json wg.json > /dev/null
"$IPAMACS" experiment reproduce --published "$SRC/data/published/thesis_2008.toml" --only camera \
  --seeds 1 --out rp --json rp.json > /dev/null 2>&1
"$IPAMACS" experiment tracking --rates 50 --cases sine1 --json tr.json > /dev/null
"$IPAMACS" experiment tg-study --out-dir tg --json tg.json > /dev/null
"$IPAMACS" experiment filter-study --out fs --json fs.json > /dev/null
"$IPAMACS" simulate move --axis x --to 1 --velocity 2 --log mvt.tsv --trace trace.tsv > /dev/null
"$IPAMACS" fit servo trace.tsv --json servo.json > /dev/null
python3 - <<'PY'
import json, re
def load(name, kind):
    d = json.load(open(name))
    assert d["schema"] == "ipamacs." + kind and d["schema_version"] == 1, name
    assert re.match(r"\d+\.\d+\.\d+$", d["ipamacs"]) and d["command"].startswith("ipamacs "), name
    return d
run = load("run.json", "run")
text = open("run.txt").read()
assert run["outcome"]["completed"] and run["outcome"]["exit_status"] == 0
assert f"{run['periods']} periods" in text and run["patterns_run"] == 9
assert run["gains"]["z"]["ti_s"] == 0.02 * run["gains"]["z"]["ti_reference_periods"]
assert len(run["tracking"]) > 0 and all(t["axis"] in "xyz" for t in run["tracking"])
arx = load("arx.json", "fit_arx")
assert f"a1  = {arx['a'][0]:+.8g}" in open("arx.txt").read()
motor = load("motor.json", "fit_motor")
assert [p["name"] for p in motor["parameters"]] == ["coulomb", "upper", "lower", "backlash"]
assert all(("standard_error" in p) for p in motor["parameters"]) and "findings" in motor
tune = load("tune.json", "tune")
assert f"cost {tune['tuned']['cost']:<11.5g}" in open("tune.txt").read()
wg = load("wg.json", "experiment_wedge_grid")
assert len(wg["runs"]) == 1 and wg["runs"][0]["force_mn"] == 1 and wg["runs"][0]["velocity_mm_s"] == 5
rp = load("rp.json", "experiment_reproduce")
assert [m["id"] for m in rp["metrics"]] == ["camera.lag_s"] and rp["metrics"][0]["published"]
tr = load("tr.json", "experiment_tracking")
assert len(tr["cases"]) == 4 and all(c["case"] == "sine1" and c["rate_hz"] == 50 for c in tr["cases"])
tg = load("tg.json", "experiment_tg_study")
assert len(tg["frequencies"]) == 6 and all(len(f["a"]) == tg["orders"]["na"] for f in tg["frequencies"])
fs = load("fs.json", "experiment_filter_study")
assert {c["smoothing"] for c in fs["cases"]} >= {"mean 10"} and "noise_free" in fs["cases"][0]
servo = load("servo.json", "fit_servo")
assert servo["replica"]["r2"] > 0.97 and servo["replica"]["identical_cycles"] <= servo["replica"]["cycles"]
print("json: run, fit_arx, fit_motor, fit_servo, tune and every experiment's document checked")
PY
echo OK
