#!/usr/bin/env bash
# The whole test suite, from a fresh clone on Debian 12 (as root or with sudo):
#   scripts/test.sh
# Installs what it needs (scripts/setup.sh), builds into build/, runs every ctest label that runs on
# the host (unit, integration, benchmark smoke runs).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build -j "$(nproc)"
ctest --test-dir build --output-on-failure -j "$(nproc)" -L 'unit|integration|benchmark'
