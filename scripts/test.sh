#!/usr/bin/env bash
# The whole test suite, from a fresh clone on Debian 12 (as root or with sudo):
#   scripts/test.sh
# Installs what it needs (scripts/setup.sh), checks function sizes (scripts/function_size.sh), builds into
# build/ with warnings as errors, runs every ctest label that runs on the host (unit, integration,
# benchmark smoke runs), then each fuzzer briefly (scripts/fuzz.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/pyvenv.sh          # build/venv: cantools, lcm, aiohttp, selenium, lizard (PyPI packages the tests use)
scripts/console_assets.sh  # build/console_web: uPlot (npm registry) for the svoc-console page tests
scripts/function_size.sh   # no product function over 150 lines or cyclomatic complexity 40 (lizard)
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSVOC_WERROR=ON >/dev/null
cmake --build build -j "$(nproc)"
ctest --test-dir build --output-on-failure -j "$(nproc)" -L 'unit|integration|benchmark|lint'

# Fuzzing (docs/FUZZING.md): every libFuzzer target, clang + ASan + UBSan, into build-fuzz/,
# 10 s each (measured 212 s with the clang build on 2 cores). Any crash / hang / leak fails the run.
echo "== fuzzers, 10 s each (scripts/fuzz.sh) =="
scripts/fuzz.sh --time 10 --no-setup

# =====================================================================================================
# SocketCAN (label vcan): the host kernel has no CAN, so these run inside a PREEMPT_RT VM with vcan0/
# vcan1 (scripts/vmrun.sh), all in ONE boot. Serially: one test takes vcan0 down and up again.
# The candump interoperability test decodes with cantools (PyPI only) from a venv in build/venv.
# =====================================================================================================
echo "== vcan tests inside the VM (scripts/vmrun.sh) =="
vm_rc=0
scripts/vmrun.sh --timeout 1800 -- ctest --test-dir build -L vcan --output-on-failure || vm_rc=$?
if ((vm_rc == 125)); then
  echo "test.sh: ************************************************************************" >&2
  echo "test.sh: *** THE VM FAILED (scripts/vmrun.sh exit 125): vcan tests were NOT run ***" >&2
  echo "test.sh: ************************************************************************" >&2
  exit 125
elif ((vm_rc == 124)); then
  echo "test.sh: *** the vcan tests did not finish within the VM timeout ***" >&2
  exit 124
elif ((vm_rc != 0)); then
  echo "test.sh: vcan tests failed inside the VM (exit $vm_rc)" >&2
  exit "$vm_rc"
fi
echo "== vcan tests passed =="
