#!/usr/bin/env bash
# One case of the fault table (cases.txt): runs its command in a fresh work folder and
# checks the exit status, a fragment of the output (stdout + stderr) and what is on disk.
#   run_case.sh IPAMACS SOURCE_DIR WORK_ROOT CASES_FILE NAME
# The command sees $IPAMACS, $SRC (source tree), $W (its work folder, also the current
# folder), $PAT, $RIG (data/patterns, data/rig), $CAL (the reference calibration) and $TD
# (tests/data). Checks after the command (comma-separated, "-" for none):
#   nolog            run.tsv was not created (nothing written)
#   log:N            run.tsv holds at least N rows and every line is complete (9 fields)
#   same:FILE:ORIG   FILE is byte for byte ORIG (an input was not overwritten)
#   nofile:FILE      FILE does not exist
set -uo pipefail
IPAMACS="$1"; SRC="$2"; ROOT="$3"; CASES="$4"; NAME="$5"
line=$(grep -E "^${NAME} \|" "$CASES" | head -1)
[ -n "$line" ] || { echo "no case '$NAME' in $CASES"; exit 2; }
IFS=$'\x1f' read -r _ status fragment after command < <(
  printf '%s' "$line" | sed -E 's/ \| /\x1f/; s/ \| /\x1f/; s/ \| /\x1f/; s/ \| /\x1f/')
W="$ROOT/$NAME"
rm -rf "$W"; mkdir -p "$W"; cd "$W" || exit 2
export IPAMACS SRC W PAT="$SRC/data/patterns" RIG="$SRC/data/rig" \
  CAL="$SRC/data/calibration/reference.calib" TD="$SRC/tests/data"
# start_emulator [ARGS]: `ipamacs emulate gcs` on an ephemeral port (ARGS added, e.g.
# --ready, --duration S), and gcs.toml: the reference rig with its three stages on it.
start_emulator() {
  "$IPAMACS" emulate gcs --listen 127.0.0.1:0 "$@" > emu.out 2>&1 &
  echo $! > emu.pid
  local port="" i
  for i in $(seq 200); do
    port=$(sed -n 's/.*listening on tcp 127\.0\.0\.1:\([0-9]*\).*/\1/p' emu.out)
    [ -n "$port" ] && break
    sleep 0.05
  done
  [ -n "$port" ] || { echo "the emulator did not start"; cat emu.out; return 1; }
  printf '[rig]\nbase = "%s"\n' "$RIG/reference.toml" > gcs.toml
  local a id=0
  for a in x y z; do
    id=$((id + 1))
    printf '[axes.%s]\nbackend = "gcs"\n[axes.%s.gcs]\naddress = "127.0.0.1:%s"\naxis = "%s"\nstage = "IPAMACS-REF-%s"\nreference = "frf"\n' \
      $a $a "$port" $id "$(echo $a | tr a-z A-Z)" >> gcs.toml
  done
}
# wait_rows FILE N: until FILE holds N rows (at most 30 s).
wait_rows() {
  local i
  for i in $(seq 600); do
    [ -f "$1" ] && [ "$(grep -vc '^#' "$1")" -ge "$2" ] && return 0
    sleep 0.05
  done
  return 1
}
export -f start_emulator wait_rows
out=$(bash -c "$command" 2>&1); got=$?
[ -f emu.pid ] && kill "$(cat emu.pid)" 2>/dev/null
fail() { printf 'FAIL %s: %s\n--- command: %s\n--- output:\n%s\n' "$NAME" "$1" "$command" "$out"; exit 1; }
[ "$got" = "$status" ] || fail "exit status $got, expected $status"
case "$out" in *"$fragment"*) ;; *) fail "output lacks '$fragment'" ;; esac
IFS=',' read -ra checks <<< "$after"
for c in "${checks[@]}"; do
  case "$c" in
    -) ;;
    nolog) [ ! -e run.tsv ] || fail "run.tsv was written" ;;
    log:*)
      n="${c#log:}"
      [ -f run.tsv ] || fail "no run.tsv"
      rows=$(grep -vc '^#' run.tsv)
      [ "$rows" -ge "$n" ] || fail "run.tsv has $rows rows, expected at least $n"
      bad=$(grep -v '^#' run.tsv | awk -F'\t' 'NF != 9' | wc -l)
      [ "$bad" = 0 ] || fail "run.tsv has $bad incomplete rows"
      if [ -s run.tsv ] && [ "$(tail -c1 run.tsv | od -An -c | tr -d ' ')" != '\n' ]; then
        fail "run.tsv ends mid-row"
      fi ;;
    same:*)
      spec="${c#same:}"; f="${spec%%:*}"; orig="${spec#*:}"
      orig=$(eval echo "$orig")
      cmp -s "$f" "$orig" || fail "$f was changed (expected the same bytes as $orig)" ;;
    nofile:*) [ ! -e "${c#nofile:}" ] || fail "${c#nofile:} was written" ;;
    *) fail "unknown check '$c'" ;;
  esac
done
echo "ok $NAME (exit $got)"
