#!/usr/bin/env bash
# clang-tidy with the check set of .clang-tidy (each check there says which bug it catches) on
# every source file of a configured build (its compile_commands.json); any finding fails.
#   scripts/tidy.sh [BUILD_DIR]     (default build/release; scripts/test.sh runs it after the
#                                    Release build)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${1:-$ROOT/build/release}"
if [ ! -f "$BUILD/compile_commands.json" ]; then
  echo "tidy: $BUILD/compile_commands.json not found: configure the build first (scripts/build.sh)" >&2
  exit 2
fi
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
# Our sources only (not _deps or generated files); headers through HeaderFilterRegex.
if ! run-clang-tidy -quiet -p "$BUILD" -j"$(nproc)" \
    "$ROOT/(app|bench|controller|core|experiments|hw|identification|live|model|pmd|session|tests|tuning)/" \
    >"$log" 2>&1; then
  sed 's/\x1b\[[0-9;]*m//g' "$log" | grep -A3 -E "(error|warning):" >&2 || tail -20 "$log" >&2
  echo "tidy: findings above (.clang-tidy)" >&2
  exit 1
fi
echo "tidy: no findings ($(grep -c '^clang-tidy' "$log") files)"
