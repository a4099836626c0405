#!/usr/bin/env bash
# Installs the Debian 12 packages ipamacs needs; skips what is present (idempotent).
# Run as root (or with sudo). Lists why each package is needed in README.md.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config      # toolchain
  libeigen3-dev                         # linear algebra, least squares
  libsundials-dev                       # CVODE: the drive ODE
  libceres-dev                          # nonlinear least squares (motor fits)
  libnlopt-dev libnlopt-cxx-dev         # gain optimisation
  libmuparser-dev                       # pattern / voltage expressions
  libcomedi-dev                         # DAQ hardware
  libgtest-dev libgmock-dev             # tests
  libbenchmark-dev                      # benchmarks
  libtomlplusplus-dev                   # rig description files (TOML)
  libcli11-dev                          # command line
  nlohmann-json3-dev                    # --json results (app/json_out.h)
  gnuplot-nox                           # plots (PNG)
  clang libclang-rt-14-dev              # libFuzzer builds of the parsers (fuzz/README.md)
  clang-format clang-tidy               # scripts/format.sh, scripts/tidy.sh (run by test.sh)
  rt-tests                              # cyclictest: the baseline of bench/rt_check_vs_cyclictest.sh
  python3                               # tests/readme/run_readme.py: the README's blocks run as a test
  libcpp-httplib-dev                    # the live view's HTTP server (run --serve, view)
  libjs-dygraphs                        # the live view's scopes (served from /usr/share/javascript)
  chromium python3-websocket            # tests/browser: the live view in a headless browser (CDP)
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
