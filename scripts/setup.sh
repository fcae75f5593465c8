#!/usr/bin/env bash
# Idempotent setup: installs the Debian packages svoc-hil needs to build, test and run its demo.
# Usage: scripts/setup.sh            (as root, or a user with sudo)
# Safe to run repeatedly: packages already installed are skipped without touching apt.
set -euo pipefail

PKGS=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev                      # fixed-size linear algebra in the controller and plant
  libsundials-dev                    # ARKODE/CVODE for the plant integration
  libgtest-dev libgmock-dev          # unit and integration tests
  libbenchmark-dev                   # Google Benchmark
  libtomlplusplus-dev                # the parameter table and scenario files (TOML)
  libcli11-dev                       # command-line parsing
  nlohmann-json3-dev                 # metrics.json
  libfmt-dev                         # formatting outside the 20 kHz path
  libssl-dev                         # OpenSSL libcrypto: HMAC-SHA256 of the operator commands
  liblcm-dev liblcm-bin libglib2.0-dev   # LCM transport, lcm-gen
  python3 python3-numpy python3-matplotlib   # plots and report (Debian's /usr/bin/python3)
  iproute2 util-linux                # private network namespace for LCM (ip, unshare)
  rt-tests                           # cyclictest (scripts/target_check.sh, scripts/rt_timing_report.sh)
  chromium chromium-driver           # svoc-console tests: a real headless browser (Selenium via chromedriver)
  xvfb xauth imagemagick liblcm-java libjchart2d-java default-jdk-headless  # lcm-spy (Java LCM; javac for the types) under Xvfb, screenshot with import
  clang-14 libclang-rt-14-dev        # fuzzing (scripts/fuzz.sh): clang + libFuzzer/ASan/UBSan runtimes
  libomp-14-dev                      # ... and OpenMP for clang (SUNDIALS' CMake config asks for it)
  gcc-arm-none-eabi qemu-system-arm  # the board core's Cortex-M4F cross build and its instruction count under QEMU
)

SUDO=
if [[ $EUID -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "setup: need root or sudo to install packages" >&2; exit 1; }
  SUDO=sudo
fi

missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'ok installed' || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  inst() { $SUDO apt-get -o DPkg::Lock::Timeout=600 -qq install -y --no-install-recommends "${missing[@]}"; }
  inst || { $SUDO apt-get -qq update && inst; }
else
  echo "setup: all ${#PKGS[@]} packages present"
fi
