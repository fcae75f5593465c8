#!/usr/bin/env bash
# The ride-through envelope, whole: every case of a test matrix (default scenarios/envelope/default.toml)
# for each controller, the heat maps, and the grid-code report.
#
#   scripts/envelope.sh [-c CONTROLLER]... [-m MATRIX] [-o OUT_DIR] [-j JOBS] [--code ieee2800|rfg|all] [--efficiency]
#
# Defaults: every controller (svoc, svoc-noest, baseline), out/envelope, all CPUs, both grid codes.
# OUT_DIR/<controller>/: the svoc-envelope outputs (results.csv, results.json, summary.md, cases/, plots/)
# and gridcode/ (scripts/gridcode_report.py). --efficiency first runs every case as its own svoc-sim
# process, one after another, timed; the envelope's summary then quotes its parallel efficiency
# against that serial time (reference / (jobs x elapsed)).
# Builds svoc-envelope and svoc-sim if needed (cmake + Ninja into build/, or $BUILD_DIR). Exit status:
# 0 if every case of every controller passed, 1 otherwise (the reports are written either way), 2 on
# bad arguments.
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
matrix="$root/scenarios/envelope/default.toml"
out="$root/out/envelope"
jobs=""
code="all"
efficiency=0
controllers=()
while [ $# -gt 0 ]; do
  case "$1" in
    -c) controllers+=("$2"); shift 2 ;;
    -m) matrix="$2"; shift 2 ;;
    -o) out="$2"; shift 2 ;;
    -j) jobs="$2"; shift 2 ;;
    --code) code="$2"; shift 2 ;;
    --efficiency) efficiency=1; shift ;;
    -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
    *) echo "envelope.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
[ ${#controllers[@]} -gt 0 ] || controllers=(svoc svoc-noest baseline)
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSVOC_WERROR=ON >/dev/null || exit 2
fi
cmake --build "$build" --target svoc-envelope svoc-sim >/dev/null || exit 2
env_bin="$build/rt_app/app/svoc-envelope"
sim_bin="$build/rt_app/app/svoc-sim"
jarg=()
[ -n "$jobs" ] && jarg=(-j "$jobs")
rc=0
for c in "${controllers[@]}"; do
  d="$out/$c"
  ref=()
  if ((efficiency)); then
    "$env_bin" -m "$matrix" -o "$d" --check >/dev/null || exit 2
    echo "envelope.sh: $c: every case as its own svoc-sim process, in series (the reference) ..."
    t0=$(date +%s.%N)
    for f in "$d"/cases/*.toml; do
      "$sim_bin" -s "$f" --solver exact --controller "$c" --no-timeseries -q >/dev/null 2>&1
      [ $? -le 3 ] || echo "envelope.sh: svoc-sim failed on $f" >&2
    done
    t1=$(date +%s.%N)
    serial=$(awk -v a="$t0" -v b="$t1" 'BEGIN {printf "%.2f", b - a}')
    echo "envelope.sh: $c: serial single svoc-sim runs: $serial s"
    ref=(--reference-s "$serial")
  fi
  "$env_bin" -m "$matrix" -o "$d" --controller "$c" --solver exact "${jarg[@]}" "${ref[@]}"
  r=$?
  [ $r -le 1 ] || exit $r
  [ $r -eq 0 ] || rc=1
  /usr/bin/python3 "$root/scripts/gridcode_report.py" "$d" --code "$code" || rc=1
done
exit $rc
