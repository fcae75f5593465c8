#!/usr/bin/env bash
# Regenerates every paper figure and the summary table from one command:
#   scripts/report.sh [OUT_DIR]          (default out/report)
# Builds svoc-sim if needed (cmake + Ninja into build/, or $BUILD_DIR), then runs scripts/report.py:
# all scenarios/paper/*.toml x {svoc, svoc-noest, baseline} on the ARKODE plant, 2 runs in parallel,
# OUT_DIR/<controller>/<scenario>/{timeseries.csv,metrics.json,*.png}, OUT_DIR/compare/*.png and
# OUT_DIR/summary.md. Extra arguments after OUT_DIR go to report.py (e.g. --jobs 1, --report-only).
# Format: docs/REPORT_FORMAT.md. Needs Debian's python3-matplotlib (/usr/bin/python3).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
out="${1:-$root/out/report}"
[ $# -gt 0 ] && shift
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$build" -G Ninja -DSVOC_WERROR=ON >/dev/null
fi
cmake --build "$build" --target svoc-sim >/dev/null
t0=$(date +%s.%N)
/usr/bin/python3 "$root/scripts/report.py" --sim "$build/rt_app/app/svoc-sim" "$out" "$@"
awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN {printf "report.sh: total %.1f s\n", b - a}'
