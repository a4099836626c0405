#!/usr/bin/env bash
# Installs missing packages, then configures and builds one build type.
#   scripts/build.sh [Release|Debug|Sanitize]   (default Release; build dir build/<type>)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TYPE="${1:-Release}"
DIR="$ROOT/build/$(echo "$TYPE" | tr '[:upper:]' '[:lower:]')"

mkdir -p "$ROOT/build"
bash "$ROOT/scripts/install-deps.sh"
cmake -S "$ROOT" -B "$DIR" -DCMAKE_BUILD_TYPE="$TYPE" -DIPAMACS_WERROR=ON > "$DIR.configure.log" 2>&1 \
  || { cat "$DIR.configure.log"; exit 1; }
cmake --build "$DIR" -j"$(nproc)"
