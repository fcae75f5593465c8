#!/usr/bin/env bash
# Load test of svoc-console (scripts/console/load_test.py): lock-step HIL throughout; 2 min without the
# console, 10 min with svoc-console + 4 headless chromium pages (on CPU 1, off svoc-rt's CPU 0), 2 min
# without again. Prints svoc-rt's throughput in each phase (goal: loaded within 5 % of the unloaded
# mean), the console's RSS growth (goal: <= 2 % after 1 min), the pages' draws/s (goal: median >= 20),
# the CPU s/s of the console and of the browsers (and their CPU per page draw), the points per redraw
# and any console / browser thread allowed off CPU 1 (goal: none). ~15 minutes.
#   scripts/console_load.sh [--load-s 600] [--base-s 120] [--browsers 4] [--warmup-s 60] [--build build]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/console_assets.sh
exec scripts/netns.sh env PYTHONPATH=scripts/console build/venv/bin/python scripts/console/load_test.py "$@"
