#!/usr/bin/env bash
# The package (docs/packaging.md), checked as a user of an installed ipamacs would meet it:
#  1. `cmake --install` of the Release build into a temporary prefix;
#  2. the installed CLI, run from an empty temporary folder, finds its data relative to itself
#     (the README's `--rig data/rig/published.toml`, a rig file with base = "data/rig/…"), and
#     holds no path of this source tree;
#  3. examples/downstream, configured with find_package(ipamacs) against that prefix only,
#     builds and runs (the control program holding 1 mN on the simulated wedge);
#  4. -DIPAMACS_WITH_COMEDI=OFF configures without comedilib and its DAQ layer builds and passes
#     its tests (a real board refused with a message, the software board there).
#   scripts/package_check.sh [RELEASE_BUILD_DIR]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${1:-$ROOT/build/release}"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
fail() { echo "package: FAIL: $*"; exit 1; }

cmake --install "$BUILD" --prefix "$TMP/prefix" > "$TMP/install.log"
[ -f "$TMP/prefix/lib/cmake/ipamacs/ipamacsConfig.cmake" ] || fail "no ipamacsConfig.cmake installed"
[ -f "$TMP/prefix/share/ipamacs/data/rig/reference.toml" ] || fail "no data installed"
IPAMACS="$TMP/prefix/bin/ipamacs"
if strings "$IPAMACS" | grep -F "$ROOT" > /dev/null; then fail "the installed binary names $ROOT"; fi

mkdir "$TMP/work" && cd "$TMP/work"
"$IPAMACS" run data/patterns/sawtooth.txt --rig data/rig/published.toml --log saw.tsv > run.txt
grep -q '9 of 9 run' run.txt || { cat run.txt; fail "the installed CLI did not run the sawtooth"; }
printf '[rig]\nbase = "data/rig/weight.toml"\n[environment]\nweight_mass_mg = 43\n' > w43.toml
"$IPAMACS" check data/patterns/sawtooth.txt --rig w43.toml | grep 'OK, 9 patterns' > /dev/null ||
  fail "base = \"data/rig/weight.toml\" did not resolve in the installed data"
"$IPAMACS" tune --help | grep -F "$TMP/prefix/share/ipamacs/data/rig/reference.toml" > /dev/null ||
  fail "the default --rig is not the installed reference rig"

cmake -S "$ROOT/examples/downstream" -B "$TMP/downstream" -DCMAKE_PREFIX_PATH="$TMP/prefix" \
  -DCMAKE_BUILD_TYPE=Release > "$TMP/downstream.log" || { cat "$TMP/downstream.log"; fail "configure"; }
cmake --build "$TMP/downstream" -j"$(nproc)" > "$TMP/downstream-build.log" ||
  { cat "$TMP/downstream-build.log"; fail "the downstream example does not build"; }
"$TMP/downstream/hold_force" | tee "$TMP/hold.txt"
grep -q 'normal force over the last second -1\.0' "$TMP/hold.txt" || fail "hold_force"

NOCOMEDI="$ROOT/build/nocomedi"
cmake -S "$ROOT" -B "$NOCOMEDI" -DCMAKE_BUILD_TYPE=Release -DIPAMACS_WITH_COMEDI=OFF \
  -DIPAMACS_FUZZ_REPLAY=OFF > "$TMP/nocomedi.log" || { cat "$TMP/nocomedi.log"; fail "OFF configure"; }
grep -q 'comedilib' "$NOCOMEDI/CMakeCache.txt" && grep -q '^COMEDI_FOUND' "$NOCOMEDI/CMakeCache.txt" &&
  fail "-DIPAMACS_WITH_COMEDI=OFF still looked for comedilib"
cmake --build "$NOCOMEDI" -j"$(nproc)" --target hw_comedi_tests > "$TMP/nocomedi-build.log" ||
  { tail -30 "$TMP/nocomedi-build.log"; fail "the DAQ layer does not build without comedilib"; }
"$NOCOMEDI/tests/hw_comedi_tests" --gtest_brief=1 > "$TMP/nocomedi-tests.log" ||
  { cat "$TMP/nocomedi-tests.log"; fail "the DAQ tests without comedilib"; }
echo "package: OK (installed CLI from a temporary folder, find_package(ipamacs) downstream, comedilib off)"
