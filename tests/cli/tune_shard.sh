#!/usr/bin/env bash
# `ipamacs tune --shard K/N` and `tune --merge` end to end (docs/protocols.md#shards): a
# multi-start search in two shards merges into the gains file of the one-process run, byte for
# byte below the header; an evaluation of those gains over a wedge grid × variants in three
# shards (given to the merge in another order) into the one-process report; refusals
# (status 1, nothing written).
#   tests/cli/tune_shard.sh IPAMACS SOURCE_DIR WORK_DIR
set -euo pipefail
IPAMACS="$1"; SRC="$2"; WORK="$3"
rm -rf "$WORK"; mkdir -p "$WORK"; cd "$WORK"
SEARCH=(tune --seeds 1 --duration 3 --starts 3 --local-evals 4 --no-noise)
"$IPAMACS" "${SEARCH[@]}" --out whole.toml > whole.txt
"$IPAMACS" "${SEARCH[@]}" --shard 1/2 --out part1.toml > /dev/null
"$IPAMACS" "${SEARCH[@]}" --shard 2/2 --out part2.toml --threads 1 > /dev/null
"$IPAMACS" tune --merge part1.toml part2.toml --out merged.toml | tee merged.txt
grep -q '^tune --merge: 2 shard files of one multi-start search' merged.txt
grep -q 'start 2 ' merged.txt
diff <(grep -v '^#' whole.toml) <(grep -v '^#' merged.toml)
"$IPAMACS" check <(printf 'dt=1000: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=0;\n') \
  --rig "$SRC/data/rig/wedge.toml" --gains merged.toml > /dev/null

printf '[environment]\ncontact_stiffness_mn_per_mm = [700, 1300]\n' > ranges.toml
EVAL=(tune --task wedge-grid --forces 1,0.5 --velocities 5 --rig "$SRC/data/rig/published.toml"
      --calib "$SRC/data/calibration/published_needle.calib" --seeds 1 --variants 2
      --variant-ranges ranges.toml --robust worst --evaluate whole.toml)
"$IPAMACS" "${EVAL[@]}" > eval_whole.txt
for k in 1 2 3; do "$IPAMACS" "${EVAL[@]}" --shard "$k/3" --out "eval$k.toml" > /dev/null; done
"$IPAMACS" tune --merge eval3.toml eval1.toml eval2.toml > eval_merged.txt
# The reports agree but for the wall time.
diff <(sed -n '/^evaluate:/,$p' eval_whole.txt | sed 's/units, [0-9.]* s/units/') \
     <(sed -n '/^evaluate:/,$p' eval_merged.txt | sed 's/units, [0-9.]* s/units/')
grep -q 'given  *0.5 mN, 5 mm/s  *reach' eval_merged.txt

set +e
"$IPAMACS" tune --merge eval1.toml eval2.toml --out refused.toml > /dev/null 2> missing.txt
s1=$?
"$IPAMACS" tune --merge part1.toml eval2.toml eval3.toml > /dev/null 2> other.txt
s2=$?
"$IPAMACS" tune --shard 1/2 --out refused.toml > /dev/null 2> sequential.txt
s3=$?
"$IPAMACS" "${SEARCH[@]}" --shard 1/2 > /dev/null 2> no_out.txt
s4=$?
set -e
[ "$s1" -eq 1 ] && [ ! -e refused.toml ] || { echo "missing shard: status $s1"; exit 1; }
grep -q 'shard 3/3 missing' missing.txt
[ "$s2" -eq 1 ] || { echo "mixed sweeps: status $s2"; exit 1; }
grep -q 'a shard of another sweep' other.txt
[ "$s3" -eq 1 ] && [ ! -e refused.toml ] || { echo "sequential: status $s3"; exit 1; }
grep -q 'sequential and cannot be split' sequential.txt
[ "$s4" -eq 1 ] || { echo "no --out: status $s4"; exit 1; }
grep -q 'needs --out PART.toml' no_out.txt
echo OK
