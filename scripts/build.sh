#!/usr/bin/env bash
# Installs missing packages, then configures and builds one build type.
#   scripts/build.sh [Release|Debug|Sanitize|Tsan]   (default Release; build dir build/<type>)
# Tsan (ThreadSanitizer) builds only the target tsan_tests: the test executables that start
# threads (tests/CMakeLists.txt); run them with ctest -L tsan.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TYPE="${1:-Release}"
DIR="$ROOT/build/$(echo "$TYPE" | tr '[:upper:]' '[:lower:]')"

mkdir -p "$ROOT/build"
bash "$ROOT/scripts/install-deps.sh"
cmake -S "$ROOT" -B "$DIR" -DCMAKE_BUILD_TYPE="$TYPE" -DIPAMACS_WERROR=ON > "$DIR.configure.log" 2>&1 \
  || { cat "$DIR.configure.log"; exit 1; }
if [ "$TYPE" = "Tsan" ]; then
  cmake --build "$DIR" -j"$(nproc)" --target tsan_tests
else
  cmake --build "$DIR" -j"$(nproc)"
fi
