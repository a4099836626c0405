#!/usr/bin/env bash
# Quick start, command 2: installs, builds, and runs the whole test suite, first in
# the Release build, then under AddressSanitizer + UndefinedBehaviorSanitizer; then the
# threaded tests (label tsan) under ThreadSanitizer. After the Release build it checks the
# formatting (scripts/format.sh), that every docs/ citation resolves (scripts/doc_links.sh),
# and runs clang-tidy (scripts/tidy.sh, the
# check set of .clang-tidy): a finding of either fails the run. After the Release tests it
# checks the package (scripts/package_check.sh: install, the downstream example, comedilib off).
#   scripts/test.sh [--no-sanitize]   (--no-sanitize: the Release pass only)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TYPES=(Release Sanitize Tsan)
if [ "${1:-}" = "--no-sanitize" ]; then TYPES=(Release); fi

for type in "${TYPES[@]}"; do
  echo "== $type: build"
  bash "$ROOT/scripts/build.sh" "$type"
  if [ "$type" = "Release" ]; then
    echo "== format"
    bash "$ROOT/scripts/format.sh"
    echo "== doc links"
    bash "$ROOT/scripts/doc_links.sh"
    echo "== clang-tidy"
    bash "$ROOT/scripts/tidy.sh" "$ROOT/build/release"
  fi
  echo "== $type: test"
  dir="$ROOT/build/$(echo "$type" | tr '[:upper:]' '[:lower:]')"
  if [ "$type" = "Tsan" ]; then
    # No suppressions: a report fails the test (halt_on_error), the second stack of a
    # deadlock report included.
    TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" \
      ctest --test-dir "$dir" --output-on-failure -j"$(nproc)" -L tsan
  else
    ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
      ctest --test-dir "$dir" --output-on-failure -j"$(nproc)"
  fi
  if [ "$type" = "Release" ]; then
    echo "== package: install, find_package(ipamacs) downstream, comedilib off"
    bash "$ROOT/scripts/package_check.sh" "$dir"
  fi
done
