#!/usr/bin/env bash
# Lock-step HIL throughput over LCM udpm: svoc-plant and svoc-rt as two processes in a private
# network namespace, a 10 s scenario, median of N runs; prints steps/s and the real-time factor
# (>= 1.0x = >= 20000 steps/s at Ts = 50 us).
#   scripts/hil_throughput.sh                          # default placement (config/svoc.toml), both solvers
#   scripts/hil_throughput.sh --placement all          # compare process placements
#   scripts/hil_throughput.sh --solver exact --runs 5 --build build
# Placements (svoc-rt loop thread, its LCM I/O thread, svoc-plant):
#   default      as configured in [rt] / [hil] (lock-step: all on CPU 0, SCHED_OTHER)
#   same-fifo    all on CPU 0, SCHED_FIFO 80
#   same-other   all on CPU 0, SCHED_OTHER
#   split-fifo   svoc-rt (loop + I/O) on CPU 0, svoc-plant on CPU 1, SCHED_FIFO 80
#   loop-alone   loop on CPU 1, I/O thread + svoc-plant on CPU 0, SCHED_FIFO 80
#   free-fifo    no pinning, SCHED_FIFO 80
#   free-other   no pinning, SCHED_OTHER (what an unconfigured machine does)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=build
RUNS=3
SOLVERS="arkode exact"
PLACEMENTS=default
SCENARIO=scenarios/hil/throughput_10s.toml
FULL=1
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build) BUILD=$2; shift 2 ;;
    --runs) RUNS=$2; shift 2 ;;
    --solver) SOLVERS=$2; shift 2 ;;
    --placement) PLACEMENTS=$2; shift 2 ;;
    --scenario) SCENARIO=$2; shift 2 ;;
    --no-full-telemetry) FULL=0; shift ;;
    -h|--help) sed -n '2,17p' "$0"; exit 0 ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
[[ "$PLACEMENTS" == all ]] && PLACEMENTS="same-fifo same-other split-fifo loop-alone free-fifo free-other"
RT=$BUILD/rt_app/app/svoc-rt
PLANT=$BUILD/plant_hil/app/svoc-plant
[[ -x $RT && -x $PLANT ]] || { echo "build first: cmake --build $BUILD (missing $RT / $PLANT)" >&2; exit 2; }
# Command authentication (docs/HIL.md "Security"): a throw-away key for this run.
KEYDIR=$(mktemp -d)
trap 'rm -rf "$KEYDIR"' EXIT
$BUILD/rt_app/app/svoc-fault keygen "$KEYDIR/ops.key" > /dev/null || { echo "build svoc-fault first" >&2; exit 2; }
export SVOC_KEY_FILE=$KEYDIR/ops.key

placement_args() {  # -> RT_ARGS, PLANT_ARGS
  case "$1" in
    default) RT_ARGS=""; PLANT_ARGS="" ;;
    same-fifo) RT_ARGS="--cpus 0 --io-cpus 0 --priority 80 --io-priority 80"; PLANT_ARGS="--cpus 0 --priority 80" ;;
    same-other) RT_ARGS="--cpus 0 --io-cpus 0 --priority 0 --io-priority 0"; PLANT_ARGS="--cpus 0 --priority 0" ;;
    split-fifo) RT_ARGS="--cpus 0 --io-cpus 0 --priority 80 --io-priority 80"; PLANT_ARGS="--cpus 1 --priority 80" ;;
    loop-alone) RT_ARGS="--cpus 1 --io-cpus 0 --priority 80 --io-priority 80"; PLANT_ARGS="--cpus 0 --priority 80" ;;
    free-fifo) RT_ARGS="--cpus none --io-cpus none --priority 80 --io-priority 80"; PLANT_ARGS="--cpus none --priority 80" ;;
    free-other) RT_ARGS="--cpus none --io-cpus none --priority 0 --io-priority 0"; PLANT_ARGS="--cpus none --priority 0" ;;
    *) echo "unknown placement $1" >&2; exit 2 ;;
  esac
  ((FULL)) || RT_ARGS="$RT_ARGS --no-full-telemetry"
}

one_run() {  # solver -> prints "steps_per_s realtime_factor"
  local out
  out=$(scripts/netns.sh sh -c "$PLANT -q -s $SCENARIO --solver $1 $PLANT_ARGS & \
        $RT -q -s $SCENARIO $RT_ARGS; rc=\$?; wait; exit \$rc" 2>&1) || { echo "run failed: $out" >&2; echo "0 0"; return; }
  local line
  line=$(grep '^svoc-rt: summary' <<<"$out")
  echo "$(sed -E 's/.*steps_per_s=([0-9]+).*/\1/' <<<"$line") $(sed -E 's/.*realtime_factor=([0-9.]+).*/\1/' <<<"$line")"
}

printf "%-12s %-7s %-28s %10s %8s\n" placement solver "runs (steps/s)" "median" "x real"
for pl in $PLACEMENTS; do
  placement_args "$pl"
  for s in $SOLVERS; do
    vals=()
    for ((i = 0; i < RUNS; i++)); do
      read -r sps _ < <(one_run "$s")
      vals+=("$sps")
    done
    med=$(printf "%s\n" "${vals[@]}" | sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')
    rtf=$(awk -v m="$med" 'BEGIN {printf "%.2f", m * 50e-6}')
    printf "%-12s %-7s %-28s %10s %7sx\n" "$pl" "$s" "${vals[*]}" "$med" "$rtf"
  done
done
